#pragma once
// What users write in JSON (scenes, camera paths), parsed strictly. nlohmann keeps
// the last of a key given twice in one object, so the first, which may be the one the
// user reads, would be ignored without a word ({"scale": 2, ..., "scale": 3}).

#include <nlohmann/json.hpp>

#include <initializer_list>
#include <string>

namespace fv {

// The document. fv::Error "FILE: not valid JSON: ..." for a syntax error,
// "FILE: line L: ..." naming the key for one given twice in an object (no line where
// the text spells the key with escapes), and an error for nesting over 64 deep.
nlohmann::json parseJsonInput(const std::string& text, const std::string& file);

// A misspelt field ("tolerence_scale", "upp") would be ignored and its default used
// without a word: fv::Error "unknown field 'K'" and `hint` for a key of `object` not
// in `known` (the fields the writer of such a file writes).
void checkFields(const nlohmann::json& object, std::initializer_list<const char*> known, const std::string& hint = "");

}  // namespace fv

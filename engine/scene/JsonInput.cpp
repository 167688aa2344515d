#include "JsonInput.h"

#include <fv/core/Error.h>

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace fv {

namespace {

constexpr int kMaxDepth = 64;

// The keys of one open object: a short list searched in place (an instance has eight
// at most), a hash set instead once there are many, so a huge object stays linear.
struct OpenObject {
  static constexpr std::size_t kListed = 16;
  std::vector<std::string> keys;
  std::unordered_set<std::string> many;
  bool insert(const std::string& k) {
    if (!many.empty()) return many.insert(k).second;
    if (std::find(keys.begin(), keys.end(), k) != keys.end()) return false;
    keys.push_back(k);
    if (keys.size() > kListed) {
      many.insert(keys.begin(), keys.end());
      keys.clear();
    }
    return true;
  }
};

// A first pass that builds nothing: nesting depth and repeated keys. (nlohmann's
// parse with a callback would do it in one pass, but its callback parser searches the
// enclosing container at every object's end: 320K objects in an array took 17 s.)
class KeyCheck : public nlohmann::json_sax<nlohmann::json> {
 public:
  bool tooDeep = false;
  std::string syntax;    // nlohmann's message for a syntax error
  std::string repeated;  // the first key found twice in one object
  std::size_t repeatedOrdinal = 0, repeatedTotal = 0;  // that occurrence, and all, of the key in the document

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override {
    if (repeated.empty()) mOpen.emplace_back();
    return enter();
  }
  bool key(string_t& k) override {
    if (!repeated.empty()) {  // only counted now, for the line
      repeatedTotal += k == repeated;
      return true;
    }
    const std::size_t ordinal = ++mSeen[k];
    if (!mOpen.empty() && !mOpen.back().insert(k)) {
      repeated = k;
      repeatedOrdinal = repeatedTotal = ordinal;
      mSeen.clear();
      mOpen.clear();  // no more checks: the rest of the pass is for syntax and counts
    }
    return true;
  }
  bool end_object() override {
    if (!mOpen.empty()) mOpen.pop_back();
    --mDepth;
    return true;
  }
  bool start_array(std::size_t) override { return enter(); }
  bool end_array() override {
    --mDepth;
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) override {
    syntax = e.what();
    return false;
  }

 private:
  bool enter() {
    if (++mDepth <= kMaxDepth) return true;
    tooDeep = true;
    return false;
  }
  int mDepth = 0;
  std::vector<OpenObject> mOpen;
  std::unordered_map<std::string, std::size_t> mSeen;  // how often each key has come so far
};

// Where `"key":` stands in the text, in order. A key written with escapes is not
// spelt in the text as it parsed, so these may be fewer than the parser's.
std::vector<std::size_t> keyOffsets(const std::string& text, const std::string& key) {
  std::vector<std::size_t> out;
  const std::string quoted = "\"" + key + "\"";
  for (std::size_t at = text.find(quoted); at != std::string::npos; at = text.find(quoted, at + 1)) {
    if (at > 0 && text[at - 1] == '\\') continue;
    std::size_t after = at + quoted.size();
    while (after < text.size() && (text[after] == ' ' || text[after] == '\t' || text[after] == '\n' || text[after] == '\r'))
      ++after;
    if (after < text.size() && text[after] == ':') out.push_back(at);
  }
  return out;
}

}  // namespace

nlohmann::json parseJsonInput(const std::string& text, const std::string& file) {
  KeyCheck check;
  const bool parsed = nlohmann::json::sax_parse(text, &check);
  if (check.tooDeep) throw errorInFile(file, "nested more than " + std::to_string(kMaxDepth) + " deep");
  if (!parsed) throw errorInFile(file, "not valid JSON: " + plainJsonError(check.syntax));
  if (!check.repeated.empty()) {
    const std::string what = "\"" + check.repeated + "\" is given twice in one object: give it once";
    // The n-th occurrence in the text is the parser's n-th only when the text spells
    // every one of them; otherwise no line rather than a wrong one.
    const std::vector<std::size_t> at = keyOffsets(text, check.repeated);
    if (at.size() == check.repeatedTotal) {
      const auto begin = text.begin();
      const auto line = std::count(begin, begin + static_cast<std::ptrdiff_t>(at[check.repeatedOrdinal - 1]), '\n');
      throw errorAtLine(file, 1 + static_cast<std::uint64_t>(line), what);
    }
    throw errorInFile(file, what);
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const std::exception& e) {  // the first pass found none; kept so no exception escapes unnamed
    throw errorInFile(file, "not valid JSON: " + plainJsonError(e.what()));
  }
}

void checkFields(const nlohmann::json& object, std::initializer_list<const char*> known, const std::string& hint) {
  for (const auto& [key, value] : object.items())
    if (std::none_of(known.begin(), known.end(), [&](const char* f) { return key == f; }))
      throw Error("unknown field '" + key + "'" + hint);
}

}  // namespace fv

#include "JsonInput.h"

#include <fv/core/Error.h>

#include <algorithm>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace fv {

namespace {

constexpr int kMaxDepth = 64;

// The keys of one open object: a short list searched in place (an instance has eight
// at most), a hash set beside it once there are many, so a huge object stays linear.
struct OpenObject {
  static constexpr std::size_t kListed = 16;
  std::vector<std::string> keys;
  std::unordered_set<std::string> many;
  bool insert(const std::string& k) {
    if (!many.empty()) return many.insert(k).second;
    if (std::find(keys.begin(), keys.end(), k) != keys.end()) return false;
    keys.push_back(k);
    if (keys.size() > kListed) many.insert(keys.begin(), keys.end());
    return true;
  }
};

// The line of the n-th (1-based) `"key":` in the text, 0 when not found (a key written
// with escapes is not spelt in the text as it parsed).
std::uint64_t lineOfKey(const std::string& text, const std::string& key, std::size_t n) {
  const std::string quoted = "\"" + key + "\"";
  for (std::size_t at = text.find(quoted); at != std::string::npos; at = text.find(quoted, at + 1)) {
    if (at > 0 && text[at - 1] == '\\') continue;
    std::size_t after = at + quoted.size();
    while (after < text.size() && (text[after] == ' ' || text[after] == '\t' || text[after] == '\n' || text[after] == '\r'))
      ++after;
    if (after >= text.size() || text[after] != ':') continue;
    if (--n == 0) return 1 + static_cast<std::uint64_t>(std::count(text.begin(), text.begin() + at, '\n'));
  }
  return 0;
}

}  // namespace

nlohmann::json parseJsonInput(const std::string& text, const std::string& file) {
  std::vector<OpenObject> open;
  std::unordered_map<std::string, std::size_t> seen;  // how often each key has come so far
  std::string repeated;
  std::size_t repeatedOrdinal = 0;
  const auto callback = [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    // Scenes and paths nest four deep; a 64 MB file of 10M nested objects held 3 GB.
    if (depth > kMaxDepth) throw Error("nested more than " + std::to_string(kMaxDepth) + " deep");
    if (event == Event::object_start) {
      open.emplace_back();
    } else if (event == Event::object_end) {
      if (!open.empty()) open.pop_back();
    } else if (event == Event::key && repeated.empty() && !open.empty()) {
      const std::string& k = parsed.get_ref<const std::string&>();
      const std::size_t ordinal = ++seen[k];
      if (!open.back().insert(k)) {
        repeated = k;
        repeatedOrdinal = ordinal;
      }
    }
    return true;
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text, callback);
  } catch (const Error& e) {
    throw errorInFile(file, e.what());
  } catch (const std::exception& e) {
    throw errorInFile(file, std::string("not valid JSON: ") + e.what());
  }
  if (!repeated.empty()) {
    const std::string what = "\"" + repeated + "\" is given twice in one object: give it once";
    if (const std::uint64_t line = lineOfKey(text, repeated, repeatedOrdinal)) throw errorAtLine(file, line, what);
    throw errorInFile(file, what);
  }
  return j;
}

}  // namespace fv

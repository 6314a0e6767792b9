#include "common/config/name_suggestion.h"

#include <algorithm>
#include <cctype>
#include <vector>

namespace rqf {
namespace {

char Lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

// Levenshtein distance, case-insensitive (a field typed in the wrong case is still a near miss).
size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> previous(b.size() + 1), current(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) previous[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t substitution = previous[j - 1] + (Lower(a[i - 1]) == Lower(b[j - 1]) ? 0 : 1);
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, substitution});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

// The '_'-separated words of a name.
std::vector<std::string_view> Words(std::string_view name) {
  std::vector<std::string_view> words;
  size_t start = 0;
  while (start <= name.size()) {
    const size_t end = std::min(name.find('_', start), name.size());
    if (end > start) words.push_back(name.substr(start, end - start));
    start = end + 1;
  }
  return words;
}

// True iff every word of `part` is a word of `whole` ("total_episodes" in "total_training_episodes").
bool WordsContained(std::string_view part, std::string_view whole) {
  const std::vector<std::string_view> whole_words = Words(whole);
  const std::vector<std::string_view> part_words = Words(part);
  if (part_words.empty()) return false;
  for (std::string_view word : part_words) {
    if (std::find(whole_words.begin(), whole_words.end(), word) == whole_words.end()) return false;
  }
  return true;
}

}  // namespace

std::string ClosestFieldName(const google::protobuf::Descriptor& message, std::string_view typo) {
  std::string best;
  size_t best_distance = std::max<size_t>(2, typo.size() / 3) + 1;
  for (int i = 0; i < message.field_count(); ++i) {
    const std::string& name = message.field(i)->name();
    // A name with a word left out or added is as near a miss as a one-letter typo.
    const size_t distance =
        (WordsContained(typo, name) || WordsContained(name, typo)) ? 1 : EditDistance(name, typo);
    if (distance < best_distance) {
      best_distance = distance;
      best = name;
    }
  }
  return best;
}

std::string EnumValueNames(const google::protobuf::EnumDescriptor& type) {
  std::string names;
  for (int i = 0; i < type.value_count(); ++i) {
    if (i > 0) names += ", ";
    names += type.value(i)->name();
  }
  return names;
}

const google::protobuf::EnumValueDescriptor* FindEnumValueIgnoringCase(
    const google::protobuf::EnumDescriptor& type, std::string_view name) {
  for (int i = 0; i < type.value_count(); ++i) {
    const std::string& candidate = type.value(i)->name();
    if (candidate.size() == name.size() && std::equal(candidate.begin(), candidate.end(), name.begin(),
                                                      [](char x, char y) { return Lower(x) == Lower(y); })) {
      return type.value(i);
    }
  }
  return nullptr;
}

}  // namespace rqf

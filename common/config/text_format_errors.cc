#include "common/config/text_format_errors.h"

#include <cctype>
#include <tuple>
#include <utility>

#include "common/config/name_suggestion.h"

namespace rqf {
namespace {

constexpr int kTabWidth = 8;  // protobuf's tokenizer's

bool IsIdentStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool IsIdentChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// The 0-based line `line` of `text`, without its newline.
std::string_view SourceLine(std::string_view text, int line) {
  size_t start = 0;
  for (int l = 0; l < line; ++l) {
    const size_t newline = text.find('\n', start);
    if (newline == std::string_view::npos) return {};
    start = newline + 1;
  }
  const size_t end = text.find('\n', start);
  return text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
}

// Spaces (tabs kept) up to tokenizer column `column` of `line`, then '^'.
std::string Caret(std::string_view line, int column) {
  std::string caret;
  int at = 0;
  for (char c : line) {
    if (at >= column) break;
    if (c == '\t') {
      caret += '\t';
      at += kTabWidth - at % kTabWidth;
    } else {
      caret += ' ';
      ++at;
    }
  }
  caret += '^';
  return caret;
}

// The text between the first pair of double quotes after `key` in `message`, or "".
std::string QuotedAfter(const std::string& message, std::string_view key) {
  const size_t at = message.find(key);
  if (at == std::string::npos) return {};
  const size_t open = message.find('"', at + key.size());
  if (open == std::string::npos) return {};
  const size_t close = message.find('"', open + 1);
  if (close == std::string::npos) return {};
  return message.substr(open + 1, close - open - 1);
}

// Byte offset of tokenizer position (line, column) in `text`, clamped to its size.
size_t OffsetOf(std::string_view text, int line, int column) {
  size_t i = 0;
  for (int l = 0; l < line && i < text.size(); ++i) {
    if (text[i] == '\n') ++l;
  }
  for (int at = 0; i < text.size() && text[i] != '\n' && at < column; ++i) {
    at += text[i] == '\t' ? kTabWidth - at % kTabWidth : 1;
  }
  return i;
}

// Tokenizer position (line, column) of byte `offset` in `text`.
std::pair<int, int> PositionOf(std::string_view text, size_t offset) {
  int line = 0, column = 0;
  for (size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 0;
    } else {
      column += text[i] == '\t' ? kTabWidth - column % kTabWidth : 1;
    }
  }
  return {line, column};
}

// Protobuf reports some errors at the token after the culprit (a bad enum value, a misspelt or repeated
// field name). Moves (line, column) back to the last whole-word occurrence of `token` before it, if any.
void MoveToToken(std::string_view text, std::string_view token, int* line, int* column) {
  if (token.empty()) return;
  size_t end = OffsetOf(text, *line, *column);
  while (end > 0) {
    const size_t at = text.rfind(token, end - 1);
    if (at == std::string_view::npos) return;
    const bool starts_word = at == 0 || !IsIdentChar(text[at - 1]);
    const bool ends_word = at + token.size() >= text.size() || !IsIdentChar(text[at + token.size()]);
    if (starts_word && ends_word && at + token.size() <= OffsetOf(text, *line, *column)) {
      std::tie(*line, *column) = PositionOf(text, at);
      return;
    }
    if (at == 0) return;
    end = at;
  }
}

}  // namespace

std::string TextFormatFieldPathAt(std::string_view text, int line, int column) {
  std::vector<std::string> open_fields;  // fields whose '{' is open, outermost first
  std::string current;                   // the field whose name was last read at this level
  bool expect_value = false;             // after ':', before its value
  int list_depth = 0;                    // inside '[ ... ]' of a value list
  int at_line = 0, at_column = 0;
  size_t i = 0;
  auto before_target = [&] { return at_line < line || (at_line == line && at_column <= column); };
  auto advance = [&] {
    if (text[i] == '\n') {
      ++at_line;
      at_column = 0;
    } else if (text[i] == '\t') {
      at_column += kTabWidth - at_column % kTabWidth;
    } else {
      ++at_column;
    }
    ++i;
  };
  while (i < text.size() && before_target()) {
    const char c = text[i];
    if (c == '#') {
      while (i < text.size() && text[i] != '\n') advance();
    } else if (c == '"' || c == '\'') {
      advance();
      while (i < text.size() && text[i] != c && text[i] != '\n') {
        if (text[i] == '\\' && i + 1 < text.size()) advance();
        advance();
      }
      if (i < text.size() && text[i] == c) advance();
      if (list_depth == 0) expect_value = false;
    } else if (IsIdentStart(c)) {
      const size_t start = i;
      while (i < text.size() && IsIdentChar(text[i])) advance();
      if (expect_value) {
        if (list_depth == 0) expect_value = false;  // an enum value or true/false
      } else {
        current = std::string(text.substr(start, i - start));
      }
    } else if (c == ':') {
      expect_value = true;
      advance();
    } else if (c == '{' || c == '<') {
      open_fields.push_back(current);
      current.clear();
      expect_value = false;
      advance();
    } else if (c == '}' || c == '>') {
      if (!open_fields.empty()) {
        current = open_fields.back();  // a following error still concerns this message's field
        open_fields.pop_back();
      }
      expect_value = list_depth > 0;
      advance();
    } else if (c == '[') {
      if (expect_value) ++list_depth;
      advance();
    } else if (c == ']') {
      if (list_depth > 0) --list_depth;
      expect_value = false;
      advance();
    } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.') {
      while (i < text.size() &&
             (IsIdentChar(text[i]) || text[i] == '-' || text[i] == '+' || text[i] == '.')) {
        advance();
      }
      if (list_depth == 0) expect_value = false;
    } else {
      advance();
    }
  }
  std::string path;
  for (const std::string& name : open_fields) {
    if (!path.empty()) path += '.';
    path += name;
  }
  if (!current.empty()) {
    if (!path.empty()) path += '.';
    path += current;
  }
  return path;
}

const google::protobuf::FieldDescriptor* FindFieldByPath(const google::protobuf::Descriptor& root,
                                                         std::string_view path) {
  const google::protobuf::Descriptor* message = &root;
  const google::protobuf::FieldDescriptor* field = nullptr;
  while (!path.empty()) {
    if (message == nullptr) return nullptr;
    const size_t dot = path.find('.');
    const std::string name(path.substr(0, dot));
    field = message->FindFieldByName(name);
    if (field == nullptr) return nullptr;
    message = field->message_type();
    path = dot == std::string_view::npos ? std::string_view() : path.substr(dot + 1);
  }
  return field;
}

TextFormatErrorCollector::TextFormatErrorCollector(std::string source_name, std::string_view text,
                                                   const google::protobuf::Descriptor* root)
    : source_name_(std::move(source_name)), text_(text), root_(root) {}

void TextFormatErrorCollector::AddError(int line, google::protobuf::io::ColumnNumber column,
                                        const std::string& message) {
  ++num_errors_;
  Add("error", line, column, message);
}

void TextFormatErrorCollector::AddWarning(int line, google::protobuf::io::ColumnNumber column,
                                          const std::string& message) {
  Add("warning", line, column, message);
}

void TextFormatErrorCollector::Add(std::string_view severity, int line, int column,
                                   const std::string& raw_message) {
  std::string message = raw_message;
  if (line >= 0) {
    // Point at the culprit rather than at the token after it.
    for (std::string_view key :
         {"has no field named", "Unknown enumeration value of", "Non-repeated field"}) {
      if (message.find(key) != std::string::npos)
        MoveToToken(text_, QuotedAfter(message, key), &line, &column);
    }
  }
  // "Expected identifier, got: " with nothing after it means the input ended early.
  if (message.size() >= 5 && message.compare(message.size() - 5, 5, "got: ") == 0) {
    message += "end of input (a '}' missing?)";
  }
  std::string entry = source_name_;
  if (line >= 0) {
    entry += ':' + std::to_string(line + 1) + ':' + std::to_string(column + 1);
  }
  entry += ": ";
  entry += severity;
  entry += ": ";
  const std::string path = line >= 0 ? TextFormatFieldPathAt(text_, line, column) : std::string();
  if (!path.empty()) entry += "field '" + path + "': ";
  entry += message;

  // A misspelt field: protobuf names the message type and the unknown name.
  if (const std::string unknown = QuotedAfter(message, "has no field named"); !unknown.empty()) {
    const std::string type_name = QuotedAfter(message, "Message type");
    const google::protobuf::Descriptor* type =
        root_ != nullptr ? root_->file()->pool()->FindMessageTypeByName(type_name) : nullptr;
    if (type != nullptr) {
      if (const std::string suggestion = ClosestFieldName(*type, unknown); !suggestion.empty()) {
        entry += " Did you mean '" + suggestion + "'?";
      }
    }
  }
  // A bad enum value: list the valid ones.
  if (message.find("Unknown enumeration value") != std::string::npos && root_ != nullptr && !path.empty()) {
    const google::protobuf::FieldDescriptor* field = FindFieldByPath(*root_, path);
    if (field != nullptr && field->enum_type() != nullptr) {
      entry += " Valid values: " + EnumValueNames(*field->enum_type()) + ".";
    }
  }
  if (line >= 0) {
    const std::string_view source_line = SourceLine(text_, line);
    if (!source_line.empty()) {
      entry += "\n    ";
      entry += source_line;
      entry += "\n    ";
      entry += Caret(source_line, column);
    }
  }
  entries_.push_back(std::move(entry));
}

std::string TextFormatErrorCollector::Report() const {
  std::string report;
  for (const std::string& entry : entries_) {
    if (!report.empty()) report += '\n';
    report += entry;
  }
  return report;
}

}  // namespace rqf

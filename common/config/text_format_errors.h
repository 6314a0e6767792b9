// Parse errors of a Protobuf text-format file, reported as a compiler would: file, line and column
// (1-based), the dotted path of the field concerned, protobuf's message, a "did you mean" for a misspelt
// field, the valid values for a bad enum value, and the offending source line with a caret under it.
//
//   configs/x.textproto:12:3: error: field 'learner.batch_sise': Message type "rqf.config.LearnerConfig"
//   has no field named "batch_sise". Did you mean 'batch_size'?
//       batch_sise: 256
//       ^
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>

namespace rqf {

class TextFormatErrorCollector : public google::protobuf::io::ErrorCollector {
 public:
  // `text` is the parsed input and must outlive the collector; `root` is the type being parsed (for field
  // paths and suggestions).
  TextFormatErrorCollector(std::string source_name, std::string_view text,
                           const google::protobuf::Descriptor* root);

  // `line` and `column` are 0-based, as protobuf's tokenizer counts them (a tab advances to a multiple of 8).
  void AddError(int line, google::protobuf::io::ColumnNumber column, const std::string& message) override;
  void AddWarning(int line, google::protobuf::io::ColumnNumber column, const std::string& message) override;

  bool has_errors() const { return num_errors_ > 0; }
  // Every error and warning in input order, each a paragraph as shown above; "" when there are none.
  std::string Report() const;

 private:
  void Add(std::string_view severity, int line, int column, const std::string& message);

  std::string source_name_;
  std::string_view text_;
  const google::protobuf::Descriptor* root_;
  std::vector<std::string> entries_;
  int num_errors_ = 0;
};

// The dotted path ("learner.batch_size", "schedule.event.malfunction.agent") of the field being written at
// the 0-based (line, column) of text-format `text`, found by scanning the nesting of braces up to there.
// Best effort: "" when the position is outside any field.
std::string TextFormatFieldPathAt(std::string_view text, int line, int column);

// The field that the dotted `path` names, starting at `root`; nullptr if a step does not exist.
const google::protobuf::FieldDescriptor* FindFieldByPath(const google::protobuf::Descriptor& root,
                                                         std::string_view path);

}  // namespace rqf

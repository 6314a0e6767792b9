#include "common/config/config_override.h"

#include <cctype>
#include <memory>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/stubs/strutil.h>
#include <google/protobuf/text_format.h>

#include "common/config/config_defaults.h"
#include "common/config/name_suggestion.h"

namespace rqf {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

std::string_view Trim(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.remove_prefix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
  return text;
}

bool IsIdentifier(std::string_view text) {
  if (text.empty() || !(std::isalpha(static_cast<unsigned char>(text[0])) || text[0] == '_')) return false;
  for (char c : text) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

// `open` + `inner` + `close`, built by appending (GCC 12 warns falsely on "x" + std::string at -O3).
std::string Wrap(std::string_view open, std::string_view inner, std::string_view close) {
  std::string text;
  text.reserve(open.size() + inner.size() + close.size());
  text.append(open).append(inner).append(close);
  return text;
}

// One step of a path: a field name and, for a repeated message, an index (-1 = none).
struct PathStep {
  std::string name;
  int index = -1;
};

// Collects the parser's messages of a one-line snippet (its columns mean nothing to the user).
class SnippetErrors : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int, google::protobuf::io::ColumnNumber, const std::string& message) override {
    if (!text_.empty()) text_ += "; ";
    text_ += message;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// Splits a value list at top-level commas (commas inside quotes or braces do not split).
std::vector<std::string_view> SplitList(std::string_view list) {
  std::vector<std::string_view> items;
  int depth = 0;
  char quote = 0;
  size_t start = 0;
  for (size_t i = 0; i < list.size(); ++i) {
    const char c = list[i];
    if (quote != 0) {
      if (c == '\\')
        ++i;
      else if (c == quote)
        quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '{' || c == '[' || c == '<') {
      ++depth;
    } else if (c == '}' || c == ']' || c == '>') {
      --depth;
    } else if (c == ',' && depth == 0) {
      items.push_back(Trim(list.substr(start, i - start)));
      start = i + 1;
    }
  }
  if (!Trim(list.substr(start)).empty() || !items.empty()) items.push_back(Trim(list.substr(start)));
  return items;
}

// Text-format spelling of one scalar value of `field`: bare strings quoted, enum names in any case.
std::string NormalizeScalar(const FieldDescriptor& field, std::string_view value) {
  if (field.cpp_type() == FieldDescriptor::CPPTYPE_STRING) {
    if (!value.empty() && (value.front() == '"' || value.front() == '\'')) return std::string(value);
    return Wrap("\"", google::protobuf::CEscape(std::string(value)), "\"");
  }
  if (field.cpp_type() == FieldDescriptor::CPPTYPE_ENUM && IsIdentifier(value)) {
    if (const auto* match = FindEnumValueIgnoringCase(*field.enum_type(), value)) return match->name();
  }
  return std::string(value);
}

// The text after "name: " in the snippet parsed for `field`.
std::string NormalizeValue(const FieldDescriptor& field, std::string_view value, bool whole_list) {
  const bool is_message = field.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE;
  if (is_message) {
    if (value.empty()) return whole_list ? "[]" : "{}";
    return whole_list && value.front() != '[' ? Wrap("[", value, "]") : std::string(value);
  }
  if (!whole_list) return NormalizeScalar(field, value);
  std::string_view inner = value;
  if (!inner.empty() && inner.front() == '[') {
    if (inner.back() != ']') return std::string(value);  // let the parser report it
    inner = Trim(inner.substr(1, inner.size() - 2));
  }
  std::string list = "[";
  bool first = true;
  for (std::string_view item : SplitList(inner)) {
    if (!first) list += ", ";
    first = false;
    list += NormalizeScalar(field, item);
  }
  list += "]";
  return list;
}

std::string DescribeType(const FieldDescriptor& field) {
  std::string type = field.is_repeated() ? "repeated " : "";
  if (field.cpp_type() == FieldDescriptor::CPPTYPE_ENUM) {
    type += "enum " + field.enum_type()->name() + " {" + EnumValueNames(*field.enum_type()) + "}";
  } else if (field.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
    type += "message " + field.message_type()->name();
  } else {
    type += field.type_name();
  }
  return type;
}

// Copies element `from_index` of repeated `field` in `from` over element `to_index` in `to`.
void CopyRepeatedElement(const Message& from, int from_index, Message* to, int to_index,
                         const FieldDescriptor& field) {
  const Reflection& in = *from.GetReflection();
  const Reflection& out = *to->GetReflection();
  const FieldDescriptor* f = &field;
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      out.SetRepeatedInt32(to, f, to_index, in.GetRepeatedInt32(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_INT64:
      out.SetRepeatedInt64(to, f, to_index, in.GetRepeatedInt64(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_UINT32:
      out.SetRepeatedUInt32(to, f, to_index, in.GetRepeatedUInt32(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_UINT64:
      out.SetRepeatedUInt64(to, f, to_index, in.GetRepeatedUInt64(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_DOUBLE:
      out.SetRepeatedDouble(to, f, to_index, in.GetRepeatedDouble(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_FLOAT:
      out.SetRepeatedFloat(to, f, to_index, in.GetRepeatedFloat(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      out.SetRepeatedBool(to, f, to_index, in.GetRepeatedBool(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_ENUM:
      out.SetRepeatedEnum(to, f, to_index, in.GetRepeatedEnum(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_STRING:
      out.SetRepeatedString(to, f, to_index, in.GetRepeatedString(from, f, from_index));
      break;
    case FieldDescriptor::CPPTYPE_MESSAGE:
      out.MutableRepeatedMessage(to, f, to_index)->CopyFrom(in.GetRepeatedMessage(from, f, from_index));
      break;
  }
}

}  // namespace

std::string OverrideFieldPath(std::string_view assignment) {
  const size_t equals = assignment.find('=');
  if (equals == std::string_view::npos) return {};
  std::string path;
  bool in_index = false;
  for (char c : Trim(assignment.substr(0, equals))) {
    if (c == '[')
      in_index = true;
    else if (c == ']')
      in_index = false;
    else if (!in_index)
      path += c;
  }
  return path;
}

Status ApplyConfigOverride(std::string_view assignment, Message* message) {
  const std::string quoted = "override '" + std::string(assignment) + "'";
  auto error = [&](const std::string& what) { return InvalidArgumentError(quoted + ": " + what); };

  const size_t equals = assignment.find('=');
  if (equals == std::string_view::npos) return error("expected path.to.field=value");
  const std::string_view path_text = Trim(assignment.substr(0, equals));
  const std::string_view value = Trim(assignment.substr(equals + 1));
  if (path_text.empty()) return error("the field path before '=' is empty");

  // Parse "a.b[2].c" into steps.
  std::vector<PathStep> steps;
  size_t start = 0;
  while (start <= path_text.size()) {
    const size_t dot = path_text.find('.', start);
    std::string_view step_text =
        path_text.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start);
    PathStep step;
    const size_t bracket = step_text.find('[');
    if (bracket != std::string_view::npos) {
      const std::string_view index_text = step_text.substr(bracket + 1);
      if (index_text.size() < 2 || index_text.back() != ']' ||
          !std::all_of(index_text.begin(), index_text.end() - 1,
                       [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }) ||
          index_text.size() > 8) {
        return error("bad index in '" + std::string(step_text) + "' (expected name[N], N >= 0)");
      }
      step.index = std::stoi(std::string(index_text.substr(0, index_text.size() - 1)));
      step_text = step_text.substr(0, bracket);
    }
    if (!IsIdentifier(step_text)) return error(Wrap("'", path_text, "' is not a field path (a.b.c)"));
    step.name = std::string(step_text);
    steps.push_back(std::move(step));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }

  // Work on a copy so that a failing override leaves `message` as it was.
  std::unique_ptr<Message> edited(message->New());
  edited->CopyFrom(*message);
  Message* current = edited.get();
  std::string walked;
  for (size_t s = 0; s < steps.size(); ++s) {
    const PathStep& step = steps[s];
    const Descriptor& type = *current->GetDescriptor();
    const FieldDescriptor* field = type.FindFieldByName(step.name);
    const std::string here = walked.empty() ? step.name : walked + "." + step.name;
    if (field == nullptr) {
      std::string what = (walked.empty() ? type.name() : walked) + " has no field '" + step.name + "'";
      if (const std::string suggestion = ClosestFieldName(type, step.name); !suggestion.empty()) {
        what += " (did you mean '" + suggestion + "'?)";
      }
      return error(what);
    }
    const Reflection& reflection = *current->GetReflection();
    if (step.index >= 0) {
      if (!field->is_repeated()) return error(here + " is not repeated and takes no index");
      const int size = reflection.FieldSize(*current, field);
      if (step.index >= size) {
        return error(here + " has " + std::to_string(size) + " element(s); index " +
                     std::to_string(step.index) + " is out of range");
      }
    }
    const std::string shown = step.index >= 0 ? here + "[" + std::to_string(step.index) + "]" : here;
    if (s + 1 < steps.size()) {
      if (field->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) {
        return error(shown + " is a " + DescribeType(*field) + ", not a message with fields");
      }
      if (field->is_repeated()) {
        if (step.index < 0) return error(shown + " is a list; name an element, e.g. " + here + "[0]");
        current = reflection.MutableRepeatedMessage(current, field, step.index);
      } else {
        current = reflection.MutableMessage(current, field);
      }
      walked = shown;
      continue;
    }

    // The last step: parse "name: value" into a fresh message of the same type, then move it over.
    const bool whole_list = field->is_repeated() && step.index < 0;
    if (field->cpp_type() == FieldDescriptor::CPPTYPE_ENUM && IsIdentifier(value) && !whole_list &&
        FindEnumValueIgnoringCase(*field->enum_type(), value) == nullptr) {
      return error(shown + " (" + DescribeType(*field) + ") has no value '" + std::string(value) + "'");
    }
    const std::string snippet = field->name() + ": " + NormalizeValue(*field, value, whole_list);
    std::unique_ptr<Message> parsed(current->New());
    SnippetErrors errors;
    google::protobuf::TextFormat::Parser parser;
    parser.RecordErrorsTo(&errors);
    if (!parser.ParseFromString(snippet, parsed.get())) {
      return error(shown + " (" + DescribeType(*field) + ") does not take '" + std::string(value) +
                   "': " + errors.text());
    }
    if (whole_list && parsed->GetReflection()->FieldSize(*parsed, field) == 0 &&
        field == config::NetworkConfig::descriptor()->FindFieldByName("hidden_sizes")) {
      // ResolveDefaults reads an empty list as "not written": the run would use the paper's widths.
      std::string widths;
      for (int width : kPaperHiddenSizes) widths += (widths.empty() ? "" : ", ") + std::to_string(width);
      return error(shown + " cannot be emptied: an empty list means the default [" + widths +
                   "]; give at least one layer width");
    }
    if (step.index >= 0) {
      if (parsed->GetReflection()->FieldSize(*parsed, field) != 1) {
        return error(shown + " takes one value, got '" + std::string(value) + "'");
      }
      CopyRepeatedElement(*parsed, 0, current, step.index, *field);
    } else {
      reflection.ClearField(current, field);
      current->MergeFrom(*parsed);
    }
  }
  message->CopyFrom(*edited);
  return Status::Ok();
}

Status ApplyConfigOverrides(const std::vector<std::string>& assignments, Message* message) {
  for (const std::string& assignment : assignments)
    RQF_RETURN_IF_ERROR(ApplyConfigOverride(assignment, message));
  return Status::Ok();
}

Status FindOverridesWithoutEffect(const config::RunConfig& config,
                                  const std::vector<std::string>& assignments) {
  // A field that only qualifies one choice of another field: (field, choice field, the choice, in force).
  struct Qualifier {
    std::string_view field;
    std::string_view choice_field;
    std::string_view choice;
    bool in_force;
  };
  const Qualifier qualifiers[] = {
      {"learner.huber_delta", "learner.loss", "HUBER",
       config.learner().loss() == config::LearnerConfig::HUBER},
      {"learner.top_fraction", "learner.target", "TOP_FRACTION_MEAN",
       config.learner().target() == config::LearnerConfig::TOP_FRACTION_MEAN},
      {"exploration.inverse_power", "exploration.epsilon_schedule", "INVERSE_POWER",
       config.exploration().epsilon_schedule() == config::ExplorationConfig::INVERSE_POWER},
  };
  std::string message;
  for (const std::string& assignment : assignments) {
    const std::string path = OverrideFieldPath(assignment);
    for (const Qualifier& q : qualifiers) {
      if (q.in_force || path != q.field) continue;
      if (!message.empty()) message += '\n';
      message += "override '" + assignment + "' has no effect: " + std::string(q.field) +
                 " is used only with " + std::string(q.choice_field) + " " + std::string(q.choice) +
                 " (add --set " + std::string(q.choice_field) + "=" + std::string(q.choice) +
                 ", or leave it out)";
    }
  }
  if (message.empty()) return Status::Ok();
  return InvalidArgumentError(std::move(message));
}

}  // namespace rqf

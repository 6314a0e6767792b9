#include "common/config/config_defaults.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

namespace rqf {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

// Sets `field` of `message` to its declared default. REQUIRES: singular, not a message.
void SetToDeclaredDefault(Message* message, const Reflection& reflection, const FieldDescriptor& field) {
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      reflection.SetInt32(message, &field, field.default_value_int32());
      break;
    case FieldDescriptor::CPPTYPE_INT64:
      reflection.SetInt64(message, &field, field.default_value_int64());
      break;
    case FieldDescriptor::CPPTYPE_UINT32:
      reflection.SetUInt32(message, &field, field.default_value_uint32());
      break;
    case FieldDescriptor::CPPTYPE_UINT64:
      reflection.SetUInt64(message, &field, field.default_value_uint64());
      break;
    case FieldDescriptor::CPPTYPE_DOUBLE:
      reflection.SetDouble(message, &field, field.default_value_double());
      break;
    case FieldDescriptor::CPPTYPE_FLOAT:
      reflection.SetFloat(message, &field, field.default_value_float());
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      reflection.SetBool(message, &field, field.default_value_bool());
      break;
    case FieldDescriptor::CPPTYPE_ENUM:
      reflection.SetEnum(message, &field, field.default_value_enum());
      break;
    case FieldDescriptor::CPPTYPE_STRING:
      reflection.SetString(message, &field, field.default_value_string());
      break;
    case FieldDescriptor::CPPTYPE_MESSAGE:
      break;
  }
}

// Fills declared defaults of `message` and of every message inside it that is present.
void FillDeclaredDefaults(Message* message) {
  const Reflection& reflection = *message->GetReflection();
  const google::protobuf::Descriptor& descriptor = *message->GetDescriptor();
  for (int i = 0; i < descriptor.field_count(); ++i) {
    const FieldDescriptor& field = *descriptor.field(i);
    if (field.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (field.is_repeated()) {
        for (int k = 0; k < reflection.FieldSize(*message, &field); ++k) {
          FillDeclaredDefaults(reflection.MutableRepeatedMessage(message, &field, k));
        }
      } else if (reflection.HasField(*message, &field)) {
        FillDeclaredDefaults(reflection.MutableMessage(message, &field));
      }
    } else if (!field.is_repeated() && field.has_default_value() && !reflection.HasField(*message, &field)) {
      SetToDeclaredDefault(message, reflection, field);
    }
  }
}

}  // namespace

void ResolveDefaults(config::RunConfig* config) {
  // Every section exists in a resolved config, even one the file never mentions.
  const Reflection& reflection = *config->GetReflection();
  const google::protobuf::Descriptor& descriptor = *config->GetDescriptor();
  for (int i = 0; i < descriptor.field_count(); ++i) {
    const FieldDescriptor& field = *descriptor.field(i);
    if (field.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE && !field.is_repeated()) {
      reflection.MutableMessage(config, &field);
    }
  }
  config::NetworkConfig& network = *config->mutable_network();
  if (network.hidden_sizes_size() == 0) {
    for (int width : kPaperHiddenSizes) network.add_hidden_sizes(width);
  }
  if (config->action_maximizer().method_case() == config::ActionMaximizerConfig::METHOD_NOT_SET) {
    config->mutable_action_maximizer()->mutable_random_search();
  }
  config::GraphConfig& graph = *config->mutable_initial_graph();
  if (!graph.has_preset() && graph.edge_size() == 0) graph.set_preset(config::GraphConfig::PAPER_BEFORE);
  FillDeclaredDefaults(config);
}

}  // namespace rqf

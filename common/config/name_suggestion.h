// "Did you mean ...?" for config errors: the closest field or enum value name to a misspelt one.
#pragma once

#include <string>
#include <string_view>

#include <google/protobuf/descriptor.h>

namespace rqf {

// The name of `message`'s field closest to `typo` by edit distance, or "" when none is close enough to be a
// plausible misspelling (edit distance above a third of the name's length, and above 2; a name that
// differs only by whole "_" words counts as distance 1).
std::string ClosestFieldName(const google::protobuf::Descriptor& message, std::string_view typo);

// The value names of `type` joined by ", ", e.g. "TANH, RELU".
std::string EnumValueNames(const google::protobuf::EnumDescriptor& type);

// The value of `type` whose name equals `name` ignoring ASCII case, or nullptr.
const google::protobuf::EnumValueDescriptor* FindEnumValueIgnoringCase(
    const google::protobuf::EnumDescriptor& type, std::string_view name);

}  // namespace rqf

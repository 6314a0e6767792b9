#include "common/transport/run_endpoint.h"

#include <fstream>
#include <sstream>
#include <string>

#include "common/atomic_file.h"

namespace rqf {

Status WriteRunEndpoint(const std::filesystem::path& run_dir, const transport::ParticipantOptions& options) {
  std::ostringstream text;
  text << "domain_id " << options.domain_id << "\n"
       << "topic_prefix " << options.topic_prefix << "\n"
       << "profile " << options.profile << "\n"
       << "profiles_dir " << options.profiles_dir << "\n"
       << "discovery_server " << options.discovery_server << "\n";
  return WriteFileAtomically(run_dir / kRunEndpointFile, text.str());
}

StatusOr<transport::ParticipantOptions> ReadRunEndpoint(const std::filesystem::path& run_dir) {
  const std::filesystem::path path = run_dir / kRunEndpointFile;
  std::ifstream in(path);
  if (!in) return NotFoundError(path.string() + " does not exist (has a learner of this run started?)");
  transport::ParticipantOptions options;
  const char* keys[] = {"domain_id", "topic_prefix", "profile", "profiles_dir", "discovery_server"};
  std::string line;
  for (int n = 0; n < 5; ++n) {
    const std::string where = path.string() + ":" + std::to_string(n + 1);
    if (!std::getline(in, line)) return DataLossError(where + ": missing the line '" + keys[n] + " ...'");
    const std::string key = keys[n];
    if (line.compare(0, key.size(), key) != 0 || (line.size() > key.size() && line[key.size()] != ' ')) {
      return DataLossError(where + ": expected '" + key + " <value>', got '" + line + "'");
    }
    const std::string value = line.size() > key.size() ? line.substr(key.size() + 1) : "";
    switch (n) {
      case 0:
        try {
          size_t used = 0;
          options.domain_id = std::stoi(value, &used);
          if (used != value.size()) throw std::invalid_argument(value);
        } catch (const std::exception&) {
          return DataLossError(where + ": domain_id '" + value + "' is not an integer");
        }
        break;
      case 1:
        options.topic_prefix = value;
        break;
      case 2:
        options.profile = value;
        break;
      case 3:
        options.profiles_dir = value;
        break;
      case 4:
        options.discovery_server = value;
        break;
    }
  }
  return options;
}

}  // namespace rqf

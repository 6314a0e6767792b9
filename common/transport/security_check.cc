#include "common/transport/security_check.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace rqf::transport {
namespace {

constexpr char kAuth[] = "dds.sec.auth.builtin.PKI-DH.";
constexpr char kAccess[] = "dds.sec.access.builtin.Access-Permissions.";

bool ReadFile(const std::string& path, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream buffer;
  buffer << in.rdbuf();
  *text = buffer.str();
  return true;
}

// The participant properties of a profiles file: <property><name>N</name><value>V</value></property>.
std::map<std::string, std::string> Properties(const std::string& xml) {
  static const std::regex kProperty(
      R"(<property>\s*<name>\s*([^<]*?)\s*</name>\s*<value>\s*([^<]*?)\s*</value>)");
  std::map<std::string, std::string> properties;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), kProperty); it != std::sregex_iterator();
       ++it) {
    properties[(*it)[1].str()] = (*it)[2].str();
  }
  return properties;
}

std::string ShellQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

bool HaveOpenssl() { return std::system("command -v openssl >/dev/null 2>&1") == 0; }

// Runs openssl with `arguments` (already quoted); its stdout and stderr in *output; true iff it exited 0.
bool Openssl(const std::string& arguments, std::string* output) {
  FILE* pipe = popen(("openssl " + arguments + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return false;
  char buffer[512];
  output->clear();
  while (std::fgets(buffer, sizeof(buffer), pipe) != nullptr) *output += buffer;
  while (!output->empty() && (output->back() == '\n' || output->back() == '\r')) output->pop_back();
  return pclose(pipe) == 0;
}

// "CN=a, O=b,C=c" and "CN=a,O=b,C=c" alike: spaces after the separating commas do not count.
std::string NormalisedSubject(std::string subject) {
  static const std::regex kCommaSpace(R"(\s*,\s*)");
  subject = std::regex_replace(subject, kCommaSpace, ",");
  const size_t first = subject.find_first_not_of(" \t\r\n");
  const size_t last = subject.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? "" : subject.substr(first, last - first + 1);
}

class Checker {
 public:
  explicit Checker(std::string profile) : profile_(std::move(profile)) {}

  // The absolute path behind property `name` (a file:/// URI), checked to be readable; "" and *status set
  // when it is not.
  std::string File(const std::map<std::string, std::string>& properties, const std::string& name,
                   TransportStatus* status) const {
    const auto it = properties.find(name);
    if (it == properties.end()) {
      *status = TransportStatus::InvalidArgument(Where(name) + "is missing (a secure profile needs it)");
      return "";
    }
    const std::string& uri = it->second;
    if (uri.rfind("file://", 0) != 0 || uri.size() < 8 || uri[7] != '/') {
      *status = TransportStatus::InvalidArgument(
          Where(name) + "'" + uri +
          "' is not a file:/// URI with an absolute path (Fast DDS reads only those, "
          "e.g. file:///etc/rqf/pki/ca.pem)");
      return "";
    }
    const std::string path = uri.substr(7);
    if (access(path.c_str(), R_OK) != 0) {
      *status =
          TransportStatus::NotFound(Where(name) + "the file " + path + " does not exist or is not readable");
      return "";
    }
    return path;
  }

  // *status set unless the file holds a PEM block whose BEGIN line contains `label`.
  void ExpectPem(const std::string& name, const std::string& path, const std::string& label,
                 TransportStatus* status) const {
    std::string text;
    if (!ReadFile(path, &text) || text.find("-----BEGIN ") == std::string::npos ||
        text.find(label + "-----") == std::string::npos) {
      *status = TransportStatus::InvalidArgument(Where(name) + path + " is not a PEM " + label +
                                                 " (no '-----BEGIN ..." + label + "-----' line)");
    }
  }

  // *status set unless the file is an S/MIME-signed document; returns its text.
  std::string ExpectSigned(const std::string& name, const std::string& path, TransportStatus* status) const {
    std::string text;
    ReadFile(path, &text);
    if (text.find("pkcs7-signature") == std::string::npos) {
      *status = TransportStatus::InvalidArgument(
          Where(name) + path + " is not an S/MIME-signed document" +
          (text.find("<dds") != std::string::npos
               ? " (it is the bare XML: sign it with openssl smime -sign -text)"
               : ""));
    }
    return text;
  }

  std::string Where(const std::string& name) const {
    return "security profile " + profile_ + ", property " + name + ": ";
  }

 private:
  std::string profile_;
};

}  // namespace

TransportStatus CheckSecurityProfile(const std::string& profile_xml_path) {
  std::string xml;
  if (!ReadFile(profile_xml_path, &xml)) {
    return TransportStatus::NotFound("security profile " + profile_xml_path +
                                     " does not exist or is not readable");
  }
  const std::map<std::string, std::string> properties = Properties(xml);
  bool secure = false;
  for (const auto& [name, value] : properties) secure = secure || name.rfind("dds.sec.", 0) == 0;
  if (!secure) return TransportStatus::Ok();

  const Checker check(profile_xml_path);
  TransportStatus status;
  const std::string ca_name = std::string(kAuth) + "identity_ca";
  const std::string cert_name = std::string(kAuth) + "identity_certificate";
  const std::string key_name = std::string(kAuth) + "private_key";
  const std::string ca = check.File(properties, ca_name, &status);
  if (!status.ok()) return status;
  const std::string cert = check.File(properties, cert_name, &status);
  if (!status.ok()) return status;
  const std::string key = check.File(properties, key_name, &status);
  if (!status.ok()) return status;
  check.ExpectPem(ca_name, ca, "CERTIFICATE", &status);
  if (!status.ok()) return status;
  check.ExpectPem(cert_name, cert, "CERTIFICATE", &status);
  if (!status.ok()) return status;
  check.ExpectPem(key_name, key, "PRIVATE KEY", &status);
  if (!status.ok()) return status;

  const bool access_control = properties.count("dds.sec.access.plugin") != 0;
  std::string permissions_ca, governance, permissions, permissions_text;
  const std::string pca_name = std::string(kAccess) + "permissions_ca";
  const std::string gov_name = std::string(kAccess) + "governance";
  const std::string perm_name = std::string(kAccess) + "permissions";
  if (access_control) {
    permissions_ca = check.File(properties, pca_name, &status);
    if (!status.ok()) return status;
    governance = check.File(properties, gov_name, &status);
    if (!status.ok()) return status;
    permissions = check.File(properties, perm_name, &status);
    if (!status.ok()) return status;
    check.ExpectPem(pca_name, permissions_ca, "CERTIFICATE", &status);
    if (!status.ok()) return status;
    check.ExpectSigned(gov_name, governance, &status);
    if (!status.ok()) return status;
    permissions_text = check.ExpectSigned(perm_name, permissions, &status);
    if (!status.ok()) return status;
  }

  if (!HaveOpenssl()) return TransportStatus::Ok();  // the signature and subject checks need it
  std::string out;
  if (!Openssl("verify -CAfile " + ShellQuote(ca) + " " + ShellQuote(cert), &out)) {
    return TransportStatus::InvalidArgument(check.Where(cert_name) + cert + " does not verify against " +
                                            ca_name + " " + ca + ": " + out);
  }
  if (!Openssl("x509 -noout -checkend 0 -in " + ShellQuote(cert), &out)) {
    return TransportStatus::InvalidArgument(check.Where(cert_name) + cert + " has expired (its notAfter)");
  }
  std::string cert_key, private_key;
  if (!Openssl("x509 -noout -pubkey -in " + ShellQuote(cert), &cert_key) ||
      !Openssl("pkey -pubout -in " + ShellQuote(key), &private_key)) {
    return TransportStatus::InvalidArgument(check.Where(key_name) + "openssl cannot read " + key + ": " +
                                            private_key);
  }
  if (cert_key != private_key) {
    return TransportStatus::InvalidArgument(check.Where(key_name) + key + " is not the key of " + cert_name +
                                            " " + cert + " (their public keys differ)");
  }
  if (!access_control) return TransportStatus::Ok();

  for (const auto& [name, path] : {std::pair{gov_name, governance}, std::pair{perm_name, permissions}}) {
    if (!Openssl("smime -verify -purpose any -in " + ShellQuote(path) + " -CAfile " +
                     ShellQuote(permissions_ca) + " -out /dev/null",
                 &out)) {
      return TransportStatus::InvalidArgument(check.Where(name) + path + " is not signed by " + pca_name +
                                              " " + permissions_ca + ": " + out);
    }
  }
  std::string subject;
  if (!Openssl("x509 -noout -subject -nameopt RFC2253 -in " + ShellQuote(cert), &subject)) {
    return TransportStatus::InvalidArgument(check.Where(cert_name) + "openssl cannot read " + cert + ": " +
                                            subject);
  }
  if (subject.rfind("subject=", 0) == 0) subject = subject.substr(8);
  static const std::regex kSubject(R"(<subject_name>\s*([^<]*?)\s*</subject_name>)");
  std::vector<std::string> grants;
  for (auto it = std::sregex_iterator(permissions_text.begin(), permissions_text.end(), kSubject);
       it != std::sregex_iterator(); ++it) {
    if (NormalisedSubject((*it)[1].str()) == NormalisedSubject(subject)) return TransportStatus::Ok();
    grants.push_back((*it)[1].str());
  }
  std::string listed;
  for (const std::string& g : grants) listed += (listed.empty() ? "'" : ", '") + g + "'";
  return TransportStatus::InvalidArgument(check.Where(perm_name) + "no <grant> of " + permissions +
                                          " has the <subject_name> '" + subject + "' of " + cert_name + " " +
                                          cert + " (RFC 2253 order, CN first); its grants have " +
                                          (listed.empty() ? std::string("none") : listed));
}

}  // namespace rqf::transport

#pragma once
// A pre-flight check of a DDS-Security profile. For nearly every mistake in the security files (a wrong
// path, a key of another identity, a document not signed by the permissions CA, a permissions subject that
// differs from the certificate's) Fast DDS 2.9 only logs "Problem creating RTPSParticipant"; this says
// which property, which file and which field.

#include <string>

#include "common/transport/transport_status.h"

namespace rqf::transport {

// Checks the files that the participant properties dds.sec.* of the Fast DDS profiles file
// `profile_xml_path` name:
//   - every URI is file:/// with an absolute path, and the file exists and is readable;
//   - identity_ca, identity_certificate and permissions_ca are PEM certificates, private_key a PEM key;
//     governance and permissions are S/MIME-signed documents (not bare XML);
// and, with the openssl command-line tool (where it is not installed these are skipped):
//   - the certificate is signed by identity_ca and has not expired; the private key is its key;
//   - governance and permissions verify against permissions_ca;
//   - the permissions hold a <grant> whose <subject_name> is the certificate's subject (RFC 2253 order).
// Ok when everything checks out, or when the profile sets no dds.sec.* property (not a secure profile).
// Otherwise NotFound (a missing file) or InvalidArgument, with a message naming the profile, the property,
// the file and what is wrong in it.
TransportStatus CheckSecurityProfile(const std::string& profile_xml_path);

}  // namespace rqf::transport

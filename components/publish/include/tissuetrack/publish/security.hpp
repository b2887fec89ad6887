#pragma once
// DDS Security as the Cyclone configuration in effect sets it: whether it is on, and a check of the
// files it names before a participant is created. Cyclone 0.10.2 refuses an expired certificate or
// a badly signed permissions document with "Not Allowed By Security" and a log line that does not
// name the file; this check names it. Configure time only. See docs/decisions/0353-dds-security.md.
#include <optional>
#include <string>
#include <vector>

namespace tt::publish {

// The entries of a comma-separated list of Cyclone configuration files, trimmed, empty ones dropped
// (publish.cyclonedds_config: "cyclonedds.xml,dds-security/security.xml" merges both, in order).
std::vector<std::string> split_config_list(const std::string& list);

// The configuration sources in effect: the entries of CYCLONEDDS_URI when set, else those of
// `cyclone_config` (comma-separated files). Each entry is a file name (optionally file://) or inline
// XML, as Cyclone reads them.
std::vector<std::string> cyclone_config_sources(const std::string& cyclone_config);

// The files of a <Security> element, as written there (file: URIs made paths).
struct SecurityFiles {
  std::string source;  // the configuration that holds <Security>
  std::string identity_ca, identity_certificate, private_key;
  std::string permissions_ca, governance, permissions;
};

// The <Security> element of the configuration in effect; nullopt: open DDS (no security plugins).
std::optional<SecurityFiles> find_security(const std::string& cyclone_config);

// Refuses, with DdsError naming the file and the element, what Cyclone would refuse without naming
// it: a missing file, an identity certificate outside its validity window, and governance or
// permissions whose S/MIME signature does not verify against the permissions CA.
void check_security_files(const SecurityFiles& files);

// The one start-up line about it: "dds: security on (...)" or "dds: security off (...)".
std::string security_log_line(const std::string& cyclone_config);

}  // namespace tt::publish

#include "tissuetrack/publish/security.hpp"

#include <openssl/bio.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>

#include "tissuetrack/publish/dds.hpp"

namespace tt::publish {

namespace {

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  return b == std::string::npos ? "" : s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

std::string strip_file_scheme(const std::string& s, const char* scheme) {
  const std::string p(scheme);
  return s.compare(0, p.size(), p) == 0 ? s.substr(p.size()) : s;
}

// The text of one configuration source without its XML comments (a comment that mentions
// <Security> turns nothing on).
std::string source_text(const std::string& source) {
  std::string text;
  if (source.front() == '<') {
    text = source;
  } else {
    std::ifstream in(strip_file_scheme(source, "file://"));
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  for (auto b = text.find("<!--"); b != std::string::npos; b = text.find("<!--", b)) {
    const auto e = text.find("-->", b);
    text.erase(b, e == std::string::npos ? std::string::npos : e + 3 - b);
  }
  return text;
}

// The text of <tag>...</tag> in `xml` (trimmed), empty when absent.
std::string element(const std::string& xml, const std::string& tag) {
  const auto b = xml.find("<" + tag + ">");
  if (b == std::string::npos) return "";
  const auto from = b + tag.size() + 2;
  const auto e = xml.find("</" + tag + ">", from);
  if (e == std::string::npos) return "";
  return trim(xml.substr(from, e - from));
}

// A file: URI of the security configuration as a path; other URIs (data:, pkcs11:) stay as written.
std::string uri_path(const std::string& uri) { return strip_file_scheme(strip_file_scheme(uri, "file://"), "file:"); }

bool checkable(const std::string& path) { return !path.empty() && path.find(':') == std::string::npos && path.find("${") == std::string::npos; }

[[noreturn]] void refuse(const std::string& file, const SecurityFiles& f, const char* field, const std::string& what) {
  throw DdsError(file + ": " + what + " (" + field + " of the DDS Security configuration '" + f.source +
                 "'; see docs/deployment.md, DDS Security)");
}

X509Ptr read_certificate(const std::string& file, const SecurityFiles& f, const char* field) {
  const Bio in(BIO_new_file(file.c_str(), "r"));
  if (!in) refuse(file, f, field, "cannot read the file");
  X509Ptr cert(PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr));
  if (!cert) refuse(file, f, field, "expected a PEM X.509 certificate");
  return cert;
}

std::string asn1_time_text(const ASN1_TIME* t) {
  const Bio out(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(out.get(), t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

void check_validity(const std::string& file, const SecurityFiles& f) {
  const X509Ptr cert = read_certificate(file, f, "Authentication/IdentityCertificate");
  if (X509_cmp_current_time(X509_get0_notBefore(cert.get())) > 0) {
    refuse(file, f, "Authentication/IdentityCertificate",
           "identity certificate not valid before " + asn1_time_text(X509_get0_notBefore(cert.get())) +
               "; expected a certificate valid now (check the clock, or make a new one)");
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) < 0) {
    refuse(file, f, "Authentication/IdentityCertificate",
           "identity certificate expired on " + asn1_time_text(X509_get0_notAfter(cert.get())) +
               "; expected a certificate valid now (make a new one with deploy/security/make-pki.sh)");
  }
}

// The S/MIME document `file` must be signed by the permissions CA, as Cyclone's access control
// plugin checks it (text content, signer chain to that CA).
void check_signed(const std::string& file, const SecurityFiles& f, const char* field) {
  const X509Ptr ca = read_certificate(f.permissions_ca, f, "AccessControl/PermissionsCA");
  const Bio in(BIO_new_file(file.c_str(), "r"));
  if (!in) refuse(file, f, field, "cannot read the file");
  BIO* content = nullptr;
  const Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content));
  const Bio content_owner(content);
  if (!p7) refuse(file, f, field, "expected an S/MIME document (openssl smime -sign -text)");
  const Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca.get());
  const Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1) {
    refuse(file, f, field,
           "S/MIME signature does not verify against the permissions CA '" + f.permissions_ca +
               "'; expected the document exactly as that CA signed it (modified, or signed by another CA)");
  }
}

void check_exists(const std::string& file, const SecurityFiles& f, const char* field) {
  if (!checkable(file)) return;  // data:, pkcs11: or ${VAR}: left to Cyclone
  if (!std::ifstream(file)) refuse(file, f, field, "no such file or not readable");
}

}  // namespace

std::vector<std::string> split_config_list(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!trim(item).empty()) out.push_back(trim(item));
  }
  return out;
}

std::vector<std::string> cyclone_config_sources(const std::string& cyclone_config) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || uri[0] == '\0') return split_config_list(cyclone_config);
  // Inline XML may hold commas: an entry starting with '<' runs to the end, as Cyclone reads it.
  const std::string u(uri);
  std::vector<std::string> out;
  std::size_t at = u.find_first_not_of(" \t\n,");
  while (at != std::string::npos) {
    if (u[at] == '<') {
      out.push_back(u.substr(at));
      break;
    }
    const auto comma = u.find(',', at);
    out.push_back(u.substr(at, comma == std::string::npos ? std::string::npos : comma - at));
    at = comma == std::string::npos ? comma : u.find_first_not_of(" \t\n,", comma);
  }
  return out;
}

std::optional<SecurityFiles> find_security(const std::string& cyclone_config) {
  for (const auto& source : cyclone_config_sources(cyclone_config)) {
    const std::string text = source_text(source);
    const auto b = text.find("<Security>");
    if (b == std::string::npos) continue;
    const std::string sec = text.substr(b, text.find("</Security>", b) - b);
    SecurityFiles f;
    f.source = source.front() == '<' ? "CYCLONEDDS_URI" : strip_file_scheme(source, "file://");
    f.identity_ca = uri_path(element(sec, "IdentityCA"));
    f.identity_certificate = uri_path(element(sec, "IdentityCertificate"));
    f.private_key = uri_path(element(sec, "PrivateKey"));
    f.permissions_ca = uri_path(element(sec, "PermissionsCA"));
    f.governance = uri_path(element(sec, "Governance"));
    f.permissions = uri_path(element(sec, "Permissions"));
    return f;
  }
  return std::nullopt;
}

void check_security_files(const SecurityFiles& f) {
  check_exists(f.identity_ca, f, "Authentication/IdentityCA");
  check_exists(f.identity_certificate, f, "Authentication/IdentityCertificate");
  check_exists(f.private_key, f, "Authentication/PrivateKey");
  check_exists(f.permissions_ca, f, "AccessControl/PermissionsCA");
  check_exists(f.governance, f, "AccessControl/Governance");
  check_exists(f.permissions, f, "AccessControl/Permissions");
  if (checkable(f.identity_certificate)) check_validity(f.identity_certificate, f);
  if (!checkable(f.permissions_ca)) return;
  if (checkable(f.governance)) check_signed(f.governance, f, "AccessControl/Governance");
  if (checkable(f.permissions)) check_signed(f.permissions, f, "AccessControl/Permissions");
}

std::string security_log_line(const std::string& cyclone_config) {
  const auto f = find_security(cyclone_config);
  if (!f) return "dds: security off (open DDS; see docs/deployment.md to turn it on)";
  return "dds: security on (DDS Security plugins from '" + f->source + "': identity " + f->identity_certificate +
         ", permissions " + f->permissions + ")";
}

}  // namespace tt::publish

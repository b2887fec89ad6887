#include "tissuetrack/publish/dds.hpp"

#include <cstdlib>
#include <filesystem>

#include "tissuetrack/publish/security.hpp"

namespace tt::publish {

dds_return_t check(dds_return_t rc, const std::string& what) {
  if (rc < 0) throw DdsError(what + ": " + dds_strretcode(rc));
  return rc;
}

Qos::Qos() : q_(dds_create_qos()) {
  if (q_ == nullptr) throw DdsError("creating a DDS QoS object: out of memory");
}
Qos::~Qos() {
  if (q_ != nullptr) dds_delete_qos(q_);
}
Qos::Qos(const Qos& other) : Qos() { check(dds_copy_qos(q_, other.q_), "copying a DDS QoS"); }
Qos& Qos::operator=(const Qos& other) {
  if (this != &other) check(dds_copy_qos(q_, other.q_), "copying a DDS QoS");
  return *this;
}
Qos& Qos::reliable(std::int64_t max_blocking_ns) {
  dds_qset_reliability(q_, DDS_RELIABILITY_RELIABLE, max_blocking_ns);
  return *this;
}
Qos& Qos::best_effort() {
  dds_qset_reliability(q_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::transient_local() {
  dds_qset_durability(q_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}
Qos& Qos::volatile_durability() {
  dds_qset_durability(q_, DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::keep_last(std::int32_t depth) {
  dds_qset_history(q_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::deadline(std::int64_t period_ns) {
  dds_qset_deadline(q_, period_ns);
  return *this;
}
Qos& Qos::liveliness_manual_by_topic(std::int64_t lease_ns) {
  dds_qset_liveliness(q_, DDS_LIVELINESS_MANUAL_BY_TOPIC, lease_ns);
  return *this;
}
Qos& Qos::liveliness_automatic(std::int64_t lease_ns) {
  dds_qset_liveliness(q_, DDS_LIVELINESS_AUTOMATIC, lease_ns);
  return *this;
}
Qos& Qos::resource_limits(std::int32_t max_samples, std::int32_t max_instances,
                          std::int32_t max_samples_per_instance) {
  dds_qset_resource_limits(q_, max_samples, max_instances, max_samples_per_instance);
  return *this;
}

void Entity::reset() noexcept {
  if (h_ > 0) (void)dds_delete(h_);
  h_ = 0;
}

namespace {
// The domain created from `cyclone_config`; 0 when CYCLONEDDS_URI or an earlier participant made it.
dds_entity_t ensure_domain(std::uint32_t domain_id, const std::string& cyclone_config) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (cyclone_config.empty() || (uri != nullptr && uri[0] != '\0')) return 0;
  std::string uri_text;
  for (const auto& file : split_config_list(cyclone_config)) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) {
      throw DdsError("Cyclone DDS configuration '" + file +
                     "': no such file (set publish.cyclonedds_config or CYCLONEDDS_URI)");
    }
    uri_text += (uri_text.empty() ? "file://" : ",file://") + std::filesystem::absolute(file).string();
  }
  const dds_entity_t d = dds_create_domain(domain_id, uri_text.c_str());
  if (d == DDS_RETCODE_PRECONDITION_NOT_MET) return 0;  // already created in this process
  return check(d, "creating DDS domain " + std::to_string(domain_id) + " from '" + cyclone_config + "'");
}
}  // namespace

Participant::Participant(std::uint32_t domain_id, const std::string& cyclone_config)
    : domain_id_(domain_id) {
  // Before Cyclone sees them: its refusal of a bad security file does not name the file.
  const auto security = find_security(cyclone_config);
  if (security) check_security_files(*security);
  domain_ = ensure_domain(domain_id, cyclone_config);
  const dds_entity_t p = dds_create_participant(domain_id, nullptr, nullptr);
  if (p < 0 && domain_ > 0) (void)dds_delete(domain_);
  participant_ = Entity(check(p, "creating a DDS participant on domain " + std::to_string(domain_id) +
                                     (security ? " with DDS Security (Cyclone's log above says why)" : "")));
}

Participant::~Participant() {
  participant_.reset();
  // Cyclone keeps an explicitly created domain and its threads until it is deleted; threads still
  // decrypting DDS Security traffic at exit would run into OpenSSL's exit-time cleanup and crash.
  if (domain_ > 0 && dds_get_children(domain_, nullptr, 0) == 0) (void)dds_delete(domain_);
}

Topic::Topic(const Participant& p, const dds_topic_descriptor_t* type, const char* name)
    : e_(check(dds_create_topic(p.get(), type, name, nullptr, nullptr),
               std::string("creating DDS topic '") + name + "'")),
      name_(name) {}

Writer::Writer(const Participant& p, const Topic& t, const Qos& qos)
    : e_(check(dds_create_writer(p.get(), t.get(), qos.get(), nullptr),
               std::string("creating a DDS writer for '") + t.name() + "'")) {}

std::uint32_t Writer::matched_readers() const noexcept {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(e_.get(), &st) < 0) return 0;
  return st.current_count;
}

Reader::Reader(const Participant& p, const Topic& t, const Qos& qos, std::uint32_t status_mask)
    : e_(check(dds_create_reader(p.get(), t.get(), qos.get(), nullptr),
               std::string("creating a DDS reader for '") + t.name() + "'")) {
  check(dds_set_status_mask(e_.get(), status_mask),
        std::string("setting the status mask of the reader for '") + t.name() + "'");
}

}  // namespace tt::publish

#pragma once
// Small RAII wrappers around Cyclone DDS entities (dds_entity_t) and QoS objects.
//
// Each wrapper owns one handle and deletes it (and with it every child entity) on destruction.
// Creation failures throw DdsError naming what was being created and Cyclone's return code.
// Not real-time safe: construct and destroy at configure/shutdown time. dds_write() itself is
// thread-safe in Cyclone; tissuetrack calls it from the publisher thread and, for CameraImage
// only, from the publisher's image encoder thread.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

#include <dds/dds.h>

namespace tt::publish {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws DdsError("<what>: <cyclone message>") when rc < 0; returns rc otherwise.
dds_return_t check(dds_return_t rc, const std::string& what);

// QoS builder: chainable setters over a dds_qos_t it owns.
class Qos {
 public:
  Qos();
  ~Qos();
  Qos(const Qos& other);
  Qos& operator=(const Qos& other);
  Qos(Qos&& other) noexcept : q_(std::exchange(other.q_, nullptr)) {}
  Qos& operator=(Qos&& other) noexcept {
    std::swap(q_, other.q_);
    return *this;
  }

  Qos& reliable(std::int64_t max_blocking_ns);
  Qos& best_effort();
  Qos& transient_local();
  Qos& volatile_durability();
  Qos& keep_last(std::int32_t depth);
  Qos& deadline(std::int64_t period_ns);  // DDS_INFINITY for none
  Qos& liveliness_manual_by_topic(std::int64_t lease_ns);
  Qos& liveliness_automatic(std::int64_t lease_ns);
  // Resource limits for keep-last-1 unkeyed topics: bounds the reader/writer history memory.
  Qos& resource_limits(std::int32_t max_samples, std::int32_t max_instances,
                       std::int32_t max_samples_per_instance);

  [[nodiscard]] const dds_qos_t* get() const { return q_; }

 private:
  dds_qos_t* q_;
};

// Owns one entity handle.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : h_(handle) {}
  ~Entity() { reset(); }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& o) noexcept : h_(std::exchange(o.h_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      reset();
      h_ = std::exchange(o.h_, 0);
    }
    return *this;
  }
  void reset() noexcept;
  [[nodiscard]] dds_entity_t get() const noexcept { return h_; }
  [[nodiscard]] explicit operator bool() const noexcept { return h_ > 0; }

 private:
  dds_entity_t h_ = 0;
};

// One DDS domain participant. If `cyclone_config` is not empty and the environment does not set
// CYCLONEDDS_URI, the domain is first created explicitly from that XML file, so the configuration
// file from tissuetrack's YAML applies; CYCLONEDDS_URI, when set, wins (Cyclone's own convention).
// The domain it created is deleted with it once no other participant uses it.
class Participant {
 public:
  Participant(std::uint32_t domain_id, const std::string& cyclone_config);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  [[nodiscard]] dds_entity_t get() const noexcept { return participant_.get(); }
  [[nodiscard]] std::uint32_t domain_id() const noexcept { return domain_id_; }

 private:
  std::uint32_t domain_id_;
  dds_entity_t domain_ = 0;  // created here: not by CYCLONEDDS_URI or an earlier participant
  Entity participant_;
};

class Topic {
 public:
  Topic(const Participant& p, const dds_topic_descriptor_t* type, const char* name);
  [[nodiscard]] dds_entity_t get() const noexcept { return e_.get(); }
  [[nodiscard]] const char* name() const noexcept { return name_; }

 private:
  Entity e_;
  const char* name_;
};

class Writer {
 public:
  Writer(const Participant& p, const Topic& t, const Qos& qos);
  [[nodiscard]] dds_entity_t get() const noexcept { return e_.get(); }
  // Number of readers currently matched (0 if the status cannot be read).
  [[nodiscard]] std::uint32_t matched_readers() const noexcept;

 private:
  Entity e_;
};

class Reader {
 public:
  // `status_mask` selects the statuses that trigger this reader's status condition.
  Reader(const Participant& p, const Topic& t, const Qos& qos, std::uint32_t status_mask);
  [[nodiscard]] dds_entity_t get() const noexcept { return e_.get(); }

 private:
  Entity e_;
};

}  // namespace tt::publish

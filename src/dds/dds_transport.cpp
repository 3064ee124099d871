#include "vcore/dds/dds_transport.hpp"

#include <dds/dds.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <new>

#include "vcore/core/error.hpp"
#include "vcore_msgs.h"

namespace vcore::dds {

using comm::Message;
using comm::MessageKind;
using comm::Rejection;

namespace {

constexpr std::size_t kKinds = comm::kNumMessageKinds;

const dds_topic_descriptor_t* descriptor(MessageKind k) {
  switch (k) {
    case MessageKind::kTrajectory: return &vcore_msgs_msg_dds__Trajectory__desc;
    case MessageKind::kCore: return &vcore_msgs_msg_dds__CoreTrajectory__desc;
    case MessageKind::kActivation: return &vcore_msgs_msg_dds__Activation__desc;
    case MessageKind::kResolved: return &vcore_msgs_msg_dds__BoundaryResolved__desc;
    case MessageKind::kState: return &vcore_msgs_msg_dds__State__desc;
  }
  return nullptr;
}

const TopicQos& qos_of(const DdsConfig& c, MessageKind k) {
  switch (k) {
    case MessageKind::kTrajectory: return c.trajectory;
    case MessageKind::kCore: return c.core;
    case MessageKind::kActivation: return c.activation;
    case MessageKind::kResolved: return c.resolved;
    case MessageKind::kState: return c.state;
  }
  return c.state;
}

std::string dds_error(dds_return_t rc) { return dds_strretcode(rc); }

// --- Domains created from DdsConfig::cyclone_config, shared by reference count.
struct DomainRef {
  dds_entity_t handle = 0;
  int refs = 0;
};
std::mutex& domain_mutex() {
  static std::mutex m;
  return m;
}
std::map<int, DomainRef>& domains() {
  static std::map<int, DomainRef> d;
  return d;
}

// --- Conversions between comm values and the idlc-generated C types ---------

void put3(double (&dst)[3], const Vec3& v) {
  dst[0] = v.x();
  dst[1] = v.y();
  dst[2] = v.z();
}
Vec3 get3(const double (&src)[3]) { return Vec3(src[0], src[1], src[2]); }

// The sample borrows the control points: no copy on publish.
template <class Sample>
void put_spline(Sample& s, const comm::SplineData& sp) {
  s.degree = sp.degree;
  s.knot_span = sp.knot_span;
  s.start_time = sp.start_time;
  s.control_points._maximum = static_cast<uint32_t>(sp.control_points.size());
  s.control_points._length = static_cast<uint32_t>(sp.control_points.size());
  s.control_points._buffer = const_cast<double*>(sp.control_points.data());
  s.control_points._release = false;
}

// kBadSize when the sequence is not 3 x N or larger than the limit (checked
// before allocating, so a hostile length costs nothing).
template <class Sample>
Rejection get_spline(const Sample& s, const comm::ValidationLimits& l, comm::SplineData& sp) {
  const uint32_t len = s.control_points._length;
  if (len % 3 != 0 || len / 3 > static_cast<uint32_t>(l.max_control_points) ||
      (len > 0 && s.control_points._buffer == nullptr))
    return Rejection::kBadSize;
  sp.degree = s.degree;
  sp.knot_span = s.knot_span;
  sp.start_time = s.start_time;
  sp.control_points = Eigen::Map<const ControlPoints>(s.control_points._buffer, 3, len / 3);
  return Rejection::kNone;
}

struct Writer {
  dds_entity_t w;
  dds_return_t operator()(const comm::TrajectoryMsg& m) const {
    vcore_msgs_msg_dds__Trajectory_ s{};
    s.sender = m.sender;
    s.sequence_number = m.sequence;
    s.stamp = m.stamp;
    s.core_version = m.core_version;
    s.core_issuer = m.core_issuer;
    put_spline(s, m.spline);
    return dds_write(w, &s);
  }
  dds_return_t operator()(const comm::CoreTrajectoryMsg& m) const {
    vcore_msgs_msg_dds__CoreTrajectory_ s{};
    s.sender = m.sender;
    s.version = m.version;
    s.stamp = m.stamp;
    s.issuer = m.issuer;
    s.receiver = m.receiver;
    put_spline(s, m.spline);
    return dds_write(w, &s);
  }
  dds_return_t operator()(const comm::ActivationMsg& m) const {
    vcore_msgs_msg_dds__Activation_ s{};
    s.sender = m.sender;
    s.receiver = m.receiver;
    s.initiator = m.initiator;
    s.initiation_time = m.initiation_time;
    put3(s.collision_point, m.collision_point);
    put3(s.endpoint1, m.endpoint1);
    put3(s.endpoint2, m.endpoint2);
    put3(s.search_direction, m.search_direction);
    s.hops = m.hops;
    return dds_write(w, &s);
  }
  dds_return_t operator()(const comm::BoundaryResolvedMsg& m) const {
    vcore_msgs_msg_dds__BoundaryResolved_ s{};
    s.sender = m.sender;
    s.initiator = m.initiator;
    s.initiation_time = m.initiation_time;
    put3(s.collision_point, m.collision_point);
    put3(s.boundary_point, m.boundary_point);
    put3(s.core_guide_point, m.core_guide_point);
    s.core_version = m.core_version;
    s.resolution_time = m.resolution_time;
    return dds_write(w, &s);
  }
  dds_return_t operator()(const comm::StateMsg& m) const {
    vcore_msgs_msg_dds__State_ s{};
    s.sender = m.sender;
    s.time = m.time;
    put3(s.position, m.state.position);
    put3(s.velocity, m.state.velocity);
    put3(s.acceleration, m.state.acceleration);
    s.status = m.status;
    return dds_write(w, &s);
  }
};

// Converts one loaned sample of `kind` into `out`.
Rejection from_sample(MessageKind kind, const void* p, const comm::ValidationLimits& l, Message& out) {
  switch (kind) {
    case MessageKind::kTrajectory: {
      const auto& s = *static_cast<const vcore_msgs_msg_dds__Trajectory_*>(p);
      comm::TrajectoryMsg m;
      m.sender = s.sender;
      m.sequence = s.sequence_number;
      m.stamp = s.stamp;
      m.core_version = s.core_version;
      m.core_issuer = s.core_issuer;
      const Rejection r = get_spline(s, l, m.spline);
      out = std::move(m);
      return r;
    }
    case MessageKind::kCore: {
      const auto& s = *static_cast<const vcore_msgs_msg_dds__CoreTrajectory_*>(p);
      comm::CoreTrajectoryMsg m;
      m.sender = s.sender;
      m.version = s.version;
      m.stamp = s.stamp;
      m.issuer = s.issuer;
      m.receiver = s.receiver;
      const Rejection r = get_spline(s, l, m.spline);
      out = std::move(m);
      return r;
    }
    case MessageKind::kActivation: {
      const auto& s = *static_cast<const vcore_msgs_msg_dds__Activation_*>(p);
      comm::ActivationMsg m;
      m.sender = s.sender;
      m.receiver = s.receiver;
      m.initiator = s.initiator;
      m.initiation_time = s.initiation_time;
      m.collision_point = get3(s.collision_point);
      m.endpoint1 = get3(s.endpoint1);
      m.endpoint2 = get3(s.endpoint2);
      m.search_direction = get3(s.search_direction);
      m.hops = s.hops;
      out = m;
      return Rejection::kNone;
    }
    case MessageKind::kResolved: {
      const auto& s = *static_cast<const vcore_msgs_msg_dds__BoundaryResolved_*>(p);
      comm::BoundaryResolvedMsg m;
      m.sender = s.sender;
      m.initiator = s.initiator;
      m.initiation_time = s.initiation_time;
      m.collision_point = get3(s.collision_point);
      m.boundary_point = get3(s.boundary_point);
      m.core_guide_point = get3(s.core_guide_point);
      m.core_version = s.core_version;
      m.resolution_time = s.resolution_time;
      out = m;
      return Rejection::kNone;
    }
    case MessageKind::kState: {
      const auto& s = *static_cast<const vcore_msgs_msg_dds__State_*>(p);
      comm::StateMsg m;
      m.sender = s.sender;
      m.time = s.time;
      m.state.position = get3(s.position);
      m.state.velocity = get3(s.velocity);
      m.state.acceleration = get3(s.acceleration);
      m.status = s.status;
      out = m;
      return Rejection::kNone;
    }
  }
  return Rejection::kBadSize;
}

// Sender of a raw sample: every type starts with `int32_t sender`.
int32_t sample_sender(const void* p) { return *static_cast<const int32_t*>(p); }

dds_qos_t* make_qos(const TopicQos& q) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, q.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_MSECS(100));
  dds_qset_durability(qos, q.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  if (q.depth > 0)
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, q.depth);
  else
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return qos;
}

}  // namespace

struct DdsTransport::Received {
  dds_time_t stamp;
  Message msg;
};

namespace {
constexpr int kMaxTakeBatch = 256;
}

void check_config(const DdsConfig& c) {
  require(c.domain_id >= 0 && c.domain_id <= 230, "DdsConfig.domain_id", c.domain_id, "0 .. 230");
  comm::check_limits(c.limits);
  require(c.topic_prefix.find_first_of(" \t\n") == std::string::npos, "DdsConfig.topic_prefix",
          c.topic_prefix, "no white space");
  require(c.trajectory.depth >= 0, "DdsConfig.trajectory.depth", c.trajectory.depth, ">= 0 (0 = keep all)");
  require(c.core.depth >= 0, "DdsConfig.core.depth", c.core.depth, ">= 0 (0 = keep all)");
  require(c.activation.depth >= 0, "DdsConfig.activation.depth", c.activation.depth, ">= 0 (0 = keep all)");
  require(c.resolved.depth >= 0, "DdsConfig.resolved.depth", c.resolved.depth, ">= 0 (0 = keep all)");
  require(c.state.depth >= 0, "DdsConfig.state.depth", c.state.depth, ">= 0 (0 = keep all)");
  require(c.take_batch >= 1 && c.take_batch <= kMaxTakeBatch, "DdsConfig.take_batch", c.take_batch, "1 .. 256");
}

std::string topic_name(const std::string& prefix, MessageKind kind) { return prefix + comm::to_string(kind); }

const char* type_name(MessageKind kind) noexcept {
  const dds_topic_descriptor_t* d = descriptor(kind);
  return d ? d->m_typename : "?";
}

DdsTransport::DdsTransport(const DdsConfig& config) : config_(config) {
  check_config(config_);
  {
    std::lock_guard<std::mutex> lock(domain_mutex());
    auto it = domains().find(config_.domain_id);
    if (it != domains().end()) {
      ++it->second.refs;
      owns_domain_ref_ = true;
    } else if (!config_.cyclone_config.empty()) {
      const dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(config_.domain_id),
                                               config_.cyclone_config.c_str());
      if (d > 0) {
        domains()[config_.domain_id] = DomainRef{d, 1};
        owns_domain_ref_ = true;
      } else if (d != DDS_RETCODE_PRECONDITION_NOT_MET) {  // not: "domain already exists"
        throw BackendError("cyclonedds", "dds_create_domain(" + std::to_string(config_.domain_id) +
                                             "): " + dds_error(d));
      }
    }
  }
  participant_ = dds_create_participant(static_cast<dds_domainid_t>(config_.domain_id), nullptr, nullptr);
  if (participant_ < 0) {
    const dds_return_t rc = participant_;
    participant_ = 0;
    release();
    throw BackendError("cyclonedds", "dds_create_participant(domain " + std::to_string(config_.domain_id) +
                                         "): " + dds_error(rc));
  }
  for (std::size_t k = 0; k < kKinds; ++k) {
    const auto kind = static_cast<MessageKind>(k);
    dds_qos_t* qos = make_qos(qos_of(config_, kind));
    const std::string name = topic_name(config_.topic_prefix, kind);
    const dds_entity_t topic = dds_create_topic(participant_, descriptor(kind), name.c_str(), qos, nullptr);
    dds_entity_t w = topic, r = topic;
    if (topic > 0) {
      w = dds_create_writer(participant_, topic, qos, nullptr);
      dds_qset_ignorelocal(qos, DDS_IGNORELOCAL_PARTICIPANT);
      r = dds_create_reader(participant_, topic, qos, nullptr);
    }
    dds_delete_qos(qos);
    if (topic < 0 || w < 0 || r < 0) {
      const dds_return_t rc = topic < 0 ? topic : (w < 0 ? w : r);
      release();
      throw BackendError("cyclonedds", "creating topic/writer/reader " + name + ": " + dds_error(rc));
    }
    writers_[k] = w;
    readers_[k] = r;
  }
  scratch_.reserve(static_cast<std::size_t>(config_.take_batch) * kKinds);
}

DdsTransport::~DdsTransport() { release(); }

void DdsTransport::release() noexcept {
  if (participant_ > 0) dds_delete(participant_);  // deletes topics, readers, writers
  participant_ = 0;
  if (owns_domain_ref_) {
    std::lock_guard<std::mutex> lock(domain_mutex());
    auto it = domains().find(config_.domain_id);
    if (it != domains().end() && --it->second.refs == 0) {
      dds_delete(it->second.handle);
      domains().erase(it);
    }
    owns_domain_ref_ = false;
  }
}

void DdsTransport::publish(const Message& msg) {
  const dds_entity_t w = writers_[msg.index()];
  const dds_return_t rc = std::visit(Writer{w}, msg);
  if (rc < 0)
    ++counters_.publish_failures;
  else
    ++counters_.published;
}

std::size_t DdsTransport::receive(std::vector<Message>& out) {
  scratch_.clear();
  const std::size_t batch = static_cast<std::size_t>(config_.take_batch);
  void* samples[kMaxTakeBatch];
  dds_sample_info_t infos[kMaxTakeBatch];
  for (std::size_t k = 0; k < kKinds; ++k) {
    const auto kind = static_cast<MessageKind>(k);
    for (;;) {
      std::fill(samples, samples + batch, nullptr);
      const dds_return_t n = dds_take(readers_[k], samples, infos, batch, static_cast<uint32_t>(batch));
      if (n < 0) {
        ++counters_.take_failures;
        break;
      }
      if (n == 0) break;
      try {
        for (dds_return_t i = 0; i < n; ++i) {
          if (!infos[i].valid_data) continue;  // dispose / unregister notifications
          const int32_t sender = sample_sender(samples[i]);
          if (config_.self_id >= 0 && sender == config_.self_id) {
            ++counters_.own_ignored;
            continue;
          }
          Message m;
          Rejection r = from_sample(kind, samples[i], config_.limits, m);
          if (r == Rejection::kNone) r = comm::validate(m, config_.limits);
          // An unknown sender outranks a malformed buffer, as in validate().
          if (r == Rejection::kBadSize && (sender < 0 || sender >= config_.limits.num_drones))
            r = Rejection::kUnknownSender;
          stats_.record(kind, r);
          if (r != Rejection::kNone) continue;
          if (config_.self_id >= 0) {
            const DroneId to = comm::receiver_of(m);
            if (to != comm::kBroadcast && to != config_.self_id) {
              ++counters_.not_addressed;
              continue;
            }
          }
          scratch_.push_back(Received{infos[i].source_timestamp, std::move(m)});
        }
      } catch (const std::bad_alloc&) {
        ++counters_.take_failures;
      }
      dds_return_loan(readers_[k], samples, n);
      if (static_cast<std::size_t>(n) < batch) break;
    }
  }
  std::stable_sort(scratch_.begin(), scratch_.end(), [](const Received& a, const Received& b) {
    return a.stamp < b.stamp;
  });
  std::size_t appended = 0;
  try {
    for (auto& r : scratch_) {
      out.push_back(std::move(r.msg));
      ++appended;
    }
  } catch (const std::bad_alloc&) {
  }
  scratch_.clear();
  return appended;
}

int DdsTransport::matched_readers(MessageKind kind) const noexcept {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(writers_[static_cast<std::size_t>(kind)], &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

int DdsTransport::matched_writers(MessageKind kind) const noexcept {
  dds_subscription_matched_status_t st{};
  if (dds_get_subscription_matched_status(readers_[static_cast<std::size_t>(kind)], &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

}  // namespace vcore::dds

// A foreign writer (plain Cyclone C API, not DdsTransport) sends malformed
// samples on rt/vcore/trajectory: DdsTransport refuses and counts them.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>
#include <vector>

#include "vcore/dds/dds_transport.hpp"
#include "vcore_msgs.h"

using namespace vcore;
using namespace vcore::comm;

TEST(DdsTransportRaw, MalformedSequenceIsRefused) {
  ASSERT_EQ(setenv("CYCLONEDDS_URI", vcore::dds::kLoopbackConfig, 1), 0);
  constexpr int kDomain = 156;
  vcore::dds::DdsConfig c;
  c.domain_id = kDomain;
  c.self_id = 1;
  c.limits.num_drones = 4;
  c.limits.max_control_points = 50;
  vcore::dds::DdsTransport rx(c);

  const dds_entity_t pp = dds_create_participant(kDomain, nullptr, nullptr);
  ASSERT_GT(pp, 0);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  // Our trajectory reader is transient-local: a volatile writer would not match.
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  const dds_entity_t topic =
      dds_create_topic(pp, &vcore_msgs_msg_dds__Trajectory__desc, "rt/vcore/trajectory", nullptr, nullptr);
  ASSERT_GT(topic, 0);
  const dds_entity_t w = dds_create_writer(pp, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(w, 0);

  auto wait_for = [](auto cond) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!cond() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return cond();
  };
  ASSERT_TRUE(wait_for([&] { return rx.matched_writers(MessageKind::kTrajectory) >= 1; }));

  std::vector<double> buf(3 * 60, 1.0);
  auto send = [&](int sender, std::uint32_t len) {
    vcore_msgs_msg_dds__Trajectory_ s{};
    s.sender = sender;
    s.degree = 3;
    s.knot_span = 0.2;
    s.control_points._length = s.control_points._maximum = len;
    s.control_points._buffer = buf.data();
    s.control_points._release = false;
    ASSERT_EQ(dds_write(w, &s), DDS_RETCODE_OK);
  };
  send(0, 31);      // not 3 x N
  send(2, 3 * 60);  // 60 > max_control_points
  send(7, 31);      // unknown sender outranks the bad size
  send(3, 3 * 10);  // valid
  std::vector<Message> in;
  ASSERT_TRUE(wait_for([&] {
    rx.receive(in);
    return rx.stats().total_accepted() + rx.stats().total_refused() == 4;
  })) << rx.stats();
  EXPECT_EQ(rx.stats().refused(MessageKind::kTrajectory, Rejection::kBadSize), 2u) << rx.stats();
  EXPECT_EQ(rx.stats().refused(Rejection::kUnknownSender), 1u) << rx.stats();
  ASSERT_EQ(in.size(), 1u);
  EXPECT_EQ(std::get<TrajectoryMsg>(in[0]).sender, 3);
  EXPECT_EQ(std::get<TrajectoryMsg>(in[0]).spline.control_points.cols(), 10);
  dds_delete(pp);
}

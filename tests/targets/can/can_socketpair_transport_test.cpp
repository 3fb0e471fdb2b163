// The socketpair transport: classic and FD frames keep their size and bytes,
// filters and the error mask follow the kernel's rule, receive deadlines
// hold, receive times come from the kernel, a full queue is kBusy (not a
// block) and a closed peer is an error.
#include <gtest/gtest.h>

#include <linux/can/error.h>

#include <cstring>

#include "targets/can/interface_state.h"
#include "targets/can/socketcan_transport.h"
#include "targets/can/socketpair_transport.h"

namespace i2a::can {
namespace {

BusFrame frame(canid_t id, uint8_t len, bool fd) {
  BusFrame f;
  f.fd = fd;
  f.frame.can_id = id;
  f.frame.len = len;
  for (uint8_t i = 0; i < len; ++i) f.frame.data[i] = static_cast<uint8_t>(0xA0 + i);
  return f;
}

TEST(CanSocketpairTransport, ClassicAndFdFramesRoundTrip) {
  auto pair = SocketpairTransport::create(true);
  ASSERT_TRUE(pair.is_ok()) << pair.status().message();
  auto& host = *pair->host;
  auto& motors = *pair->motors;
  ASSERT_EQ(host.send(frame(0x123, 8, false)), TxOutcome::kSent);
  ASSERT_EQ(host.send(frame(0x124, 64, true)), TxOutcome::kSent);
  BusFrame got;
  const int64_t before = realtime_ns();
  ASSERT_EQ(motors.receive(&got, monotonic_ns() + 100000000), RxOutcome::kFrame);
  EXPECT_FALSE(got.fd);
  EXPECT_EQ(got.frame.can_id, 0x123u);
  EXPECT_EQ(got.frame.len, 8);
  EXPECT_EQ(got.frame.data[7], 0xA7);
  // The kernel stamped the message when it was queued, before we read it.
  EXPECT_GT(got.rx_time_ns, before - 1000000000);
  EXPECT_LE(got.rx_time_ns, realtime_ns());
  ASSERT_EQ(motors.receive(&got, monotonic_ns() + 100000000), RxOutcome::kFrame);
  EXPECT_TRUE(got.fd);
  EXPECT_EQ(got.frame.len, 64);
  EXPECT_EQ(got.frame.data[63], static_cast<uint8_t>(0xA0 + 63));
}

TEST(CanSocketpairTransport, ClassicOnlyRefusesFdAndOversizedFrames) {
  auto pair = SocketpairTransport::create(false);
  ASSERT_TRUE(pair.is_ok());
  EXPECT_EQ(pair->host->send(frame(0x1, 8, true)), TxOutcome::kError);
  EXPECT_NE(std::string(pair->host->last_error()).find("FD frame on a classic-only transport"), std::string::npos);
  EXPECT_EQ(pair->host->send(frame(0x1, 9, false)), TxOutcome::kError);
}

TEST(CanSocketpairTransport, DeadlineIsKept) {
  auto pair = SocketpairTransport::create(false);
  ASSERT_TRUE(pair.is_ok());
  BusFrame got;
  const int64_t start = monotonic_ns();
  EXPECT_EQ(pair->motors->receive(&got, start + 3000000), RxOutcome::kTimeout);
  const int64_t waited = monotonic_ns() - start;
  EXPECT_GE(waited, 3000000);
  EXPECT_LT(waited, 500000000);  // generous: a loaded machine, but no endless wait
  // A deadline in the past returns at once.
  EXPECT_EQ(pair->motors->receive(&got, start), RxOutcome::kTimeout);
}

TEST(CanSocketpairTransport, FiltersAndErrorMaskFollowTheKernelRule) {
  ReceiveFilters f;
  ASSERT_TRUE(f.add_exact_standard_id(0x11));
  ASSERT_TRUE(f.add_exact_standard_id(0x12));
  f.error_mask = CAN_ERR_BUSOFF;
  auto pair = SocketpairTransport::create(false, f);
  ASSERT_TRUE(pair.is_ok());
  auto& motors = *pair->motors;
  BusFrame err_crtl = frame(CAN_ERR_FLAG | CAN_ERR_CRTL, CAN_ERR_DLC, false);
  BusFrame err_busoff = frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC, false);
  for (const BusFrame& b : {frame(0x10, 8, false), frame(0x11 | CAN_EFF_FLAG, 8, false), frame(0x11 | CAN_RTR_FLAG, 0, false),
                            err_crtl, frame(0x12, 8, false), err_busoff, frame(0x11, 8, false)}) {
    ASSERT_EQ(motors.send(b), TxOutcome::kSent);
  }
  BusFrame got;
  ASSERT_EQ(pair->host->receive(&got, monotonic_ns() + 100000000), RxOutcome::kFrame);
  EXPECT_EQ(got.frame.can_id, 0x12u);
  ASSERT_EQ(pair->host->receive(&got, monotonic_ns() + 100000000), RxOutcome::kFrame);
  EXPECT_EQ(got.frame.can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
  ASSERT_EQ(pair->host->receive(&got, monotonic_ns() + 100000000), RxOutcome::kFrame);
  EXPECT_EQ(got.frame.can_id, 0x11u);
  EXPECT_EQ(pair->host->receive(&got, monotonic_ns() + 2000000), RxOutcome::kTimeout);

  ReceiveFilters inverted;
  inverted.filters[0] = can_filter{0x11 | CAN_INV_FILTER, CAN_SFF_MASK};
  inverted.count = 1;
  canfd_frame a{};
  a.can_id = 0x11;
  EXPECT_FALSE(inverted.passes(a));
  a.can_id = 0x13;
  EXPECT_TRUE(inverted.passes(a));
  EXPECT_TRUE(ReceiveFilters::accept_all().passes(a));
  EXPECT_FALSE(ReceiveFilters().passes(a));
  ReceiveFilters full;
  for (size_t i = 0; i < kMaxFilters; ++i) EXPECT_TRUE(full.add_exact_standard_id(static_cast<canid_t>(i)));
  EXPECT_FALSE(full.add_exact_standard_id(0x7FF));
}

TEST(CanSocketpairTransport, FullQueueIsBusyAndClosedPeerIsAnError) {
  auto pair = SocketpairTransport::create(false);
  ASSERT_TRUE(pair.is_ok());
  TxOutcome last = TxOutcome::kSent;
  int sent = 0;
  for (int i = 0; i < 100000 && last == TxOutcome::kSent; ++i) {
    last = pair->host->send(frame(0x1, 8, false));
    sent += last == TxOutcome::kSent ? 1 : 0;
  }
  EXPECT_EQ(last, TxOutcome::kBusy) << "after " << sent << " frames";
  EXPECT_NE(std::string(pair->host->last_error()).find("send queue full"), std::string::npos);
  pair->motors->shut_down();
  BusFrame got;
  // Frames already queued are still delivered, then the closed peer shows.
  RxOutcome r = RxOutcome::kFrame;
  for (int i = 0; i <= sent && r == RxOutcome::kFrame; ++i) r = pair->motors->receive(&got, monotonic_ns() + 100000000);
  EXPECT_EQ(r, RxOutcome::kError);
  EXPECT_EQ(pair->motors->send(frame(0x1, 8, false)), TxOutcome::kError);
}

}  // namespace
}  // namespace i2a::can

namespace i2a::can {
namespace {

// libsocketcan's view on this host (no CAN needed): the loopback link has no
// CAN controller, an absent interface is an error naming it.
TEST(CanInterfaceState, VirtualAndMissingLinks) {
  auto lo = read_interface_state("lo");
  ASSERT_TRUE(lo.is_ok()) << lo.status().message();
  EXPECT_FALSE(lo->has_controller);
  EXPECT_TRUE(check_interface_ready("lo", 1000000).is_ok());
  auto missing = read_interface_state("nosuch0");
  ASSERT_FALSE(missing.is_ok());
  EXPECT_EQ(missing.status().message(), "CAN interface 'nosuch0': no such interface");
  EXPECT_STREQ(controller_state_name(ControllerState::kBusOff), "BUS-OFF");
}

TEST(CanSocketCanTransport, OpenFailsWithANamedReason) {
  SocketCanOptions o;
  o.interface = "";
  auto t = SocketCanTransport::open(o);
  ASSERT_FALSE(t.is_ok());
  EXPECT_NE(t.status().message().find("expected a name of 1 to 15 characters"), std::string::npos);
  o.interface = "vcan0";
  t = SocketCanTransport::open(o);
  if (kernel_has_can_raw()) GTEST_SKIP() << "this kernel has CAN; the VM test covers opening";
  ASSERT_FALSE(t.is_ok());
  EXPECT_NE(t.status().message().find("this kernel has no CAN support"), std::string::npos) << t.status().message();
}

}  // namespace
}  // namespace i2a::can

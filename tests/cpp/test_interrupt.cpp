// The interrupt hook: a poll stops a simulation with Interrupted (not a
// SimulationError the fits would recover from), only the thread that installed
// it polls, and a request reaches every thread until it is cleared.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"
#include "alexcore/interrupt.hpp"

using namespace alexcore;

namespace {

Trajectory fall(double t_end) {
  ModelBuilder b;
  Inertia I;
  I.mass = 1.0;
  I.I_com = Matrix3::Identity();
  b.add_body("body", "world", JointType::FreeFlyer, SE3(), I);
  System sys;
  sys.model = b.build();
  InputTable in;
  in.t = (VectorX(2) << 0.0, t_end).finished();
  in.u = MatrixX::Zero(2, 0);
  const State x0{neutral(sys.model), VectorX::Zero(sys.model.nv), VectorX()};
  return simulate(sys, VectorX(), in, x0, VectorX::LinSpaced(11, 0.0, t_end));
}

}  // namespace

TEST(Interrupt, APollStopsASimulationUntilCleared) {
  std::atomic<int> polls{0};
  set_interrupt_poll([&] { return ++polls > 0; });
  EXPECT_THROW(fall(10.0), Interrupted);
  EXPECT_EQ(polls, 1);
  EXPECT_THROW(fall(10.0), Interrupted);  // the request stands, without another poll
  EXPECT_EQ(polls, 1);
  set_interrupt_poll(nullptr);
  clear_interrupt();
  EXPECT_NEAR(fall(1.0).q(10, 2), 0.5 * 9.81, 1e-3);  // falls freely again (z down)
}

TEST(Interrupt, OnlyTheInstallingThreadPollsButEveryThreadSeesARequest) {
  std::atomic<int> polls{0};
  set_interrupt_poll([&] {
    ++polls;
    return false;
  });
  std::thread([] { EXPECT_NO_THROW(check_interrupt()); }).join();
  EXPECT_EQ(polls, 0);
  request_interrupt();
  std::thread([] { EXPECT_THROW(check_interrupt(), Interrupted); }).join();
  set_interrupt_poll(nullptr);
  clear_interrupt();
  EXPECT_NO_THROW(check_interrupt());
}

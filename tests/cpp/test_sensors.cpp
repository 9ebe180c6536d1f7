// Sensor model and Dryden turbulence from C++ (the fit loop's side): a capsule
// with a canopy fixed above it, the marker pose fit, and the gust statistics.
#include <gtest/gtest.h>

#include <cmath>

#include "alexcore/algorithms.hpp"
#include "alexcore/sensors.hpp"
#include "alexcore/turbulence.hpp"

using namespace alexcore;

namespace {
Inertia box(double m) {
  Inertia I;
  I.mass = m;
  I.I_com = Matrix3::Identity() * m;
  return I;
}
Matrix3 rpy(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Vector3::UnitZ()) * Eigen::AngleAxisd(p, Vector3::UnitY()) *
          Eigen::AngleAxisd(r, Vector3::UnitX())).toRotationMatrix();
}
struct Rig {
  Model model;
  SensorConfig cfg;
  Rig() {
    ModelBuilder b;
    b.add_body("capsule", "", JointType::FreeFlyer, SE3(), box(100.0));
    b.add_body("canopy", "capsule", JointType::Fixed, SE3(rpy(0, -0.2, 0), Vector3(0.1, 0.0, -5.35)), box(13.0));
    model = b.build();
    cfg.canopy = 1;
    cfg.markers = {Vector3(0.8, -1.2, 0.25), Vector3(0.8, 1.2, 0.25), Vector3(-0.8, -1.2, 0.25),
                   Vector3(-0.8, 1.2, 0.25)};
    cfg.camera.position = Vector3(0, 0, -0.3);
    cfg.camera.R = rpy(M_PI, 0.0, M_PI / 2);
    cfg.camera_true = cfg.camera;
  }
};
}  // namespace

TEST(Sensors, LevelCapsuleReadsMinusGAndTheRelativePose) {
  Rig rig;
  Data data(rig.model);
  VectorX q = neutral(rig.model), v = VectorX::Zero(rig.model.nv), a = VectorX::Zero(rig.model.nv);
  v(0) = 10.0;
  VectorX y(kSensorChannels);
  measure(rig.model, data, rig.cfg, q, v, a, y);
  EXPECT_NEAR(y(5), -9.81, 1e-12);
  EXPECT_NEAR(y(12), 10.0, 1e-12);
  EXPECT_NEAR(y(15), 0.1 - rig.cfg.xm_ref, 1e-12);
  EXPECT_NEAR(y(17), 0.0, 1e-12);
  EXPECT_TRUE(y.allFinite());
}

TEST(Sensors, MisalignedCameraBiasesTheDerivedPoseOnly) {
  Rig rig;
  Data data(rig.model);
  const VectorX q = neutral(rig.model), z = VectorX::Zero(rig.model.nv);
  VectorX y0(kSensorChannels), y1(kSensorChannels);
  measure(rig.model, data, rig.cfg, q, z, z, y0);
  rig.cfg.camera_true.R = rig.cfg.camera.R * rpy(0.0, 0.0, 2.0 * M_PI / 180.0);
  measure(rig.model, data, rig.cfg, q, z, z, y1);
  EXPECT_NEAR(y1(17) - y0(17), 2.0 * M_PI / 180.0, 1e-4);  // camera yaw -> psi_rel
  EXPECT_GT((y1.tail<8>() - y0.tail<8>()).norm(), 1.0);    // the pixels move
  EXPECT_LT((y1.head<15>() - y0.head<15>()).norm(), 1e-12);
}

TEST(Sensors, OnlyTheAnglesGivenInPlusMinusPiAreWrapped) {
  const std::vector<std::string>& names = sensor_channel_names();
  int wrapped = 0;
  for (int c = 0; c < kSensorChannels; ++c) {
    const bool angle = names[c] == "phi" || names[c] == "psi" || names[c] == "psi_rel";
    EXPECT_EQ(is_wrapped_angle(c), angle) << names[c];
    wrapped += is_wrapped_angle(c);
  }
  EXPECT_EQ(wrapped, static_cast<int>(wrapped_angle_channels().size()));
}

TEST(Sensors, PoseFromPixelsRecoversThePose) {
  Rig rig;
  CanopyPose truth;
  truth.R = rpy(0.05, -0.25, 0.1);
  truth.p = Vector3(0.3, -0.2, -5.2);
  const MarkerPixels uv = project_markers(rig.cfg.camera, rig.cfg.markers, truth.R, truth.p);
  CanopyPose start = truth;
  start.R = truth.R * exp3(Vector3(0.03, -0.02, 0.05));
  start.p += Vector3(0.1, -0.1, 0.2);
  const CanopyPose fit = canopy_pose_from_pixels(rig.cfg.camera, rig.cfg.markers, uv, start);
  ASSERT_TRUE(fit.converged);
  EXPECT_LT((fit.R - truth.R).norm(), 1e-10);
  EXPECT_LT((fit.p - truth.p).norm(), 1e-10);
}

TEST(Turbulence, SeriesHasTheDrydenVarianceAndIsReproducible) {
  const DrydenScales s = dryden_scales(15.0, 30.0);
  const MatrixX g = turbulence_series(15.0, 30.0, 10.0, 0.1, 1.0e5, 5);
  for (int j = 0; j < 3; ++j) {
    const double mean = g.col(j).mean();
    const double sd = std::sqrt((g.col(j).array() - mean).square().mean());
    EXPECT_NEAR(sd / s.sigma(j), 1.0, 0.06) << "component " << j;
  }
  EXPECT_EQ(g, turbulence_series(15.0, 30.0, 10.0, 0.1, 1.0e5, 5));
  EXPECT_THROW(turbulence_series(15.0, 30.0, 0.0, 0.1, 10.0, 5), ModelError);
}

// The geometric steps of the turntable calibration on exact synthetic poses: a board
// turning about a known, tilted axis at a known speed.
#include <cmath>

#include <gtest/gtest.h>

#include "panicle3d/calibration/turntable_steps.h"
#include "panicle3d/core/error.h"

namespace panicle3d::calibration {
namespace {

constexpr double kRadPerDeg = M_PI / 180.0;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kRadPerDeg;
}

// The board as the camera sees it while the table turns about `axis` through `centre`
// (camera frame): at time t it is the first pose turned by speed * t.
struct Turn {
  Eigen::Vector3d axis = Eigen::Vector3d(0.05, -0.99, 0.12).normalized();  // image-up, tilted
  Eigen::Vector3d centre = Eigen::Vector3d(20, 80, 1700);
  double speed_deg_per_s = 2.0;
  Eigen::Isometry3d first = Eigen::Isometry3d::Identity();

  Turn() {
    first.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    first.translation() = centre + Eigen::Vector3d(250, 30, -100);
  }
  BoardView ViewAt(double time_s) const {
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(speed_deg_per_s * time_s * kRadPerDeg, axis).toRotationMatrix();
    turn.translation() = centre - turn.linear() * centre;
    return {"view_" + std::to_string(int(time_s)) + ".jpg", 1000.0 * time_s, {}, turn * first};
  }
  std::vector<BoardView> ViewsAt(const std::vector<double>& times_s) const {
    std::vector<BoardView> views;
    for (const double t : times_s) views.push_back(ViewAt(t));
    return views;
  }
};

std::vector<Eigen::Vector3d> Origins(const std::vector<BoardView>& views) {
  std::vector<Eigen::Vector3d> origins;
  for (const auto& v : views) origins.push_back(v.camera_from_board.translation());
  return origins;
}

TurntableOptions Options() {
  TurntableOptions o;
  o.images_dir = "turntable";
  o.timestamps = "turntable/timestamps.txt";
  return o;
}

TEST(CalibrationTurntableSteps, MinimumVarianceAxisIsTheNormalOfTheTrajectory) {
  Turn turn;
  const std::vector<BoardView> views = turn.ViewsAt({0, 10, 20, 35, 50, 60, 75});
  const Eigen::Vector3d axis = MinimumVarianceAxis(Origins(views));
  EXPECT_LT(AngleDeg(axis, turn.axis), 1e-9);
  // An axis given pointing down the image comes back pointing up (y <= 0).
  turn.axis = -turn.axis;
  const Eigen::Vector3d flipped = MinimumVarianceAxis(Origins(turn.ViewsAt({0, 10, 20, 35, 50, 60, 75})));
  EXPECT_LT(AngleDeg(flipped, -turn.axis), 1e-9);
  EXPECT_LT(flipped.y(), 0);
}

TEST(CalibrationTurntableSteps, MeanRotationAxisIsTheTurnAxisOnTheReferenceSide) {
  const Turn turn;
  const std::vector<BoardView> views = turn.ViewsAt({0, 15, 30, 45, 80, 120});
  EXPECT_LT(AngleDeg(MeanRotationAxis(views, turn.axis), turn.axis), 1e-9);
  EXPECT_LT(AngleDeg(MeanRotationAxis(views, -turn.axis), -turn.axis), 1e-9);
  // Views without relative rotation leave the reference as it is.
  const Eigen::Vector3d reference(0, -1, 0);
  const BoardView still{"still.jpg", 0, {}, Eigen::Isometry3d::Identity()};
  EXPECT_EQ(MeanRotationAxis({still, still}, reference), reference);
}

TEST(CalibrationTurntableSteps, AnglesAreUnwrappedAcrossTheBoardsBackSide) {
  const Turn turn;
  // 0..100 s at 2 deg/s is 200 deg; the views between 40 and 80 s (80 deg) are missing.
  const std::vector<double> times{0, 10, 20, 30, 40, 80, 90, 100, 110, 130, 150, 170, 190};
  const std::vector<double> angles = UnwrappedAngles(turn.ViewsAt(times), turn.axis);
  ASSERT_EQ(angles.size(), times.size());
  for (std::size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(angles[i], 2.0 * times[i], 1e-9) << times[i];
  // About the opposite axis the same turn has the opposite sign.
  const std::vector<double> opposite = UnwrappedAngles(turn.ViewsAt(times), -turn.axis);
  for (std::size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(opposite[i], -2.0 * times[i], 1e-9) << times[i];
}

TEST(CalibrationTurntableSteps, CircleCentreIsOnTheAxisAtTheBoardsHeight) {
  const Turn turn;
  const std::vector<Eigen::Vector3d> origins = Origins(turn.ViewsAt({0, 7, 19, 33, 52, 70}));
  const Eigen::Vector3d centre = CircleCentre(origins, turn.axis);
  // The foot of the first origin on the axis: on the axis, at the trajectory's height.
  const Eigen::Vector3d offset = origins[0] - turn.centre;
  const Eigen::Vector3d expected = turn.centre + offset.dot(turn.axis) * turn.axis;
  EXPECT_LT((centre - expected).norm(), 1e-6);
}

TEST(CalibrationTurntableSteps, SpeedFitIsTheLineThroughExactPoints) {
  double intercept = 0;
  EXPECT_NEAR(FitSpeed({0, 1, 2.5, 4}, {3, 5, 8, 11}, &intercept), 2.0, 1e-12);
  EXPECT_NEAR(intercept, 3.0, 1e-12);
  // Points off any line: the least-squares slope and intercept.
  EXPECT_NEAR(FitSpeed({0, 1, 2, 3}, {1, -1.5, -3.5, -6}, &intercept), -2.3, 1e-12);
  EXPECT_NEAR(intercept, 0.95, 1e-12);
}

TEST(CalibrationTurntableSteps, SecondsCountFromTheFirstView) {
  const Turn turn;
  const std::vector<double> seconds = SecondsSinceFirst(turn.ViewsAt({12, 14.5, 30}));
  EXPECT_EQ(seconds, (std::vector<double>{0, 2.5, 18}));
}

TEST(CalibrationTurntableSteps, TurnSpanBelowTheMinimumIsRejected) {
  TurntableOptions options = Options();
  options.min_turn_deg = 90;
  EXPECT_DOUBLE_EQ(CheckTurnSpan({10, -20, 85, 40}, options), 105.0);
  try {
    CheckTurnSpan({0, 30, 60, 89}, options);
    FAIL() << "an 89 deg turn accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("89.0 deg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("turntable"), std::string::npos) << e.what();
  }
}

TEST(CalibrationTurntableSteps, AnAngleOffTheConstantSpeedLineNamesItsView) {
  const Turn turn;
  const std::vector<BoardView> views = turn.ViewsAt({0, 10, 20, 30, 40, 50});
  AxisEstimate estimate;
  estimate.rig.angular_speed_deg_per_s = 2.0;
  estimate.view_angles_deg = {0, 20.5, 40, 59.5, 80, 100};  // within 2 deg of the line
  const TurntableOptions options = Options();
  EXPECT_NO_THROW(CheckAnglesFollowTimes(views, estimate, options));
  // 6 deg ahead: the fitted intercept (at the estimate's speed) takes 0.57 of it.
  estimate.view_angles_deg = {0, 20, 40, 66, 80, 100};
  try {
    CheckAnglesFollowTimes(views, estimate, options);
    FAIL() << "a view 5 deg off the line accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("view_30.jpg is 5.43 deg off"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("timestamps.txt"), std::string::npos) << e.what();
  }
}

TEST(CalibrationTurntableSteps, SpeedFarFromTheNominalOneIsWarned) {
  TurntableOptions options = Options();
  options.nominal_speed_deg_per_s = -2.0;
  options.speed_warning_fraction = 0.01;
  EXPECT_FALSE(SpeedWarning(-2.019, options));
  const std::optional<std::string> warning = SpeedWarning(-2.03, options);
  ASSERT_TRUE(warning);
  EXPECT_NE(warning->find("-2.0300 deg/s"), std::string::npos) << *warning;
  EXPECT_NE(warning->find("1.50 %"), std::string::npos) << *warning;
}

}  // namespace
}  // namespace panicle3d::calibration

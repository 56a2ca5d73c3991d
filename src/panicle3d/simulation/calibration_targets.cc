#include "panicle3d/simulation/calibration_targets.h"

#include <cmath>

#include <Eigen/Geometry>

#include "panicle3d/core/error.h"
#include "panicle3d/simulation/random.h"

namespace panicle3d::simulation {
namespace {

double Radians(double degrees) { return degrees * M_PI / 180.0; }

// Outer corners of the printed area (one-square margin around the squares).
std::vector<Eigen::Vector3d> OuterCorners(const ChessboardSpec& b) {
  const double s = b.square_mm;
  const double u0 = -2 * s, u1 = s * b.squares_x, v0 = -2 * s, v1 = s * b.squares_y;
  return {{u0, v0, 0}, {u1, v0, 0}, {u0, v1, 0}, {u1, v1, 0}};
}

}  // namespace

std::vector<BoardPose> SampleIntrinsicBoardPoses(const Camera& camera, const ChessboardSpec& board, int count,
                                                 std::uint64_t seed) {
  Random random(seed ^ 0xC0FFEEull);
  std::vector<BoardPose> poses;
  const Eigen::Vector3d board_centre(0.5 * (board.squares_x - 2) * board.square_mm,
                                     0.5 * (board.squares_y - 2) * board.square_mm, 0.0);
  const double margin = 0.02 * camera.width;
  for (int attempt = 0; int(poses.size()) < count && attempt < 200000; ++attempt) {
    // Cycle the aim over a 3x3 grid of image cells so the corners of the lens are covered.
    const int cell = int(poses.size()) % 9;
    const Eigen::Vector2d aim((cell % 3 + random.Uniform(0.1, 0.9)) / 3.0 * camera.width,
                              (cell / 3 + random.Uniform(0.1, 0.9)) / 3.0 * camera.height);
    const double distance = random.Uniform(900.0, 1800.0);
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(Radians(random.Uniform(-20, 20)), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(Radians(random.Uniform(-40, 40)), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(Radians(random.Uniform(-40, 40)), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    BoardPose pose;
    pose.R = R;
    pose.t = camera.Unproject(aim) * distance - R * board_centre;
    // The printed side (-z of the board) must face the camera.
    if ((R * -Eigen::Vector3d::UnitZ()).dot(pose.t) >= 0) continue;
    bool inside = true;
    for (const auto& corner : OuterCorners(board)) {
      const Eigen::Vector3d x = pose.Apply(corner);
      const Eigen::Vector2d pixel = camera.Project(x);
      if (x.z() <= 100 || pixel.x() < margin || pixel.y() < margin || pixel.x() > camera.width - margin ||
          pixel.y() > camera.height - margin) {
        inside = false;
        break;
      }
    }
    if (inside) poses.push_back(pose);
  }
  if (int(poses.size()) < count) {
    ThrowInputError("could not place {} chessboard views inside a {}x{} image; use a larger image or fewer views",
                    count, camera.width, camera.height);
  }
  return poses;
}

BoardPose TurntableBoardPose(const ChessboardSpec& board) {
  const double lean = Radians(15.0);
  const Eigen::Vector3d x_axis(0, 1, 0);                             // camera's right at the first view
  const Eigen::Vector3d y_axis(std::sin(lean), 0, -std::cos(lean));  // down the leaning board
  BoardPose pose;
  pose.R.col(0) = x_axis;
  pose.R.col(1) = y_axis;
  pose.R.col(2) = x_axis.cross(y_axis);  // away from the camera
  const Eigen::Vector3d centre(30.0, 20.0, 60.0 + 0.5 * (board.squares_y + 2) * board.square_mm);
  const Eigen::Vector3d inner_centre(0.5 * (board.squares_x - 2) * board.square_mm,
                                     0.5 * (board.squares_y - 2) * board.square_mm, 0.0);
  pose.t = centre - pose.R * inner_centre;
  return pose;
}

Primitive MakeBoardPrimitive(const ChessboardSpec& board, const BoardPose& frame_from_board) {
  Eigen::Matrix3d axes;
  axes.row(0) = frame_from_board.R.col(0).transpose();
  axes.row(1) = frame_from_board.R.col(1).transpose();
  axes.row(2) = -frame_from_board.R.col(2).transpose();  // printed side
  Primitive p = MakeBoard(frame_from_board.t, axes, board.squares_x, board.squares_y, board.square_mm);
  p.object_id = 1;
  return p;
}

}  // namespace panicle3d::simulation

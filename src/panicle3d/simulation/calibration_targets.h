#pragma once
// Chessboard scenes for calibrating the simulated rig: boards held at varied poses in
// front of the camera (intrinsics, Zhang) and a board standing on the turntable
// (rotation axis).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "panicle3d/core/rig.h"
#include "panicle3d/simulation/primitives.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::simulation {

struct ChessboardSpec {
  int squares_x = 15;  // squares along the board's x axis -> 14 inner corners
  int squares_y = 10;  // -> 9 inner corners
  double square_mm = 30.0;
  int InnerCornersX() const { return squares_x - 1; }
  int InnerCornersY() const { return squares_y - 1; }

  void Declare(OptionSet& set);  // board_squares_x, board_squares_y, board_square_mm
  void Check() const;
};

// Board frame as OpenCV's calibration uses it: origin at the first inner corner, x along
// the 14-corner rows, y along the 9-corner columns, z into the board (away from a camera
// that sees the printed side).
struct BoardPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d Apply(const Eigen::Vector3d& board_point) const { return R * board_point + t; }
};

// `count` camera-from-board poses at 0.9-1.8 m, tilted up to 40 deg, spread over the
// image so that every part of the lens is sampled; the whole board is always in view.
std::vector<BoardPose> SampleIntrinsicBoardPoses(const Camera& camera, const ChessboardSpec& board, int count,
                                                 std::uint64_t seed);

// Plant-from-board pose of a board standing on the turntable, printed side toward the
// camera at the first view and leaning back 15 deg.
BoardPose TurntableBoardPose(const ChessboardSpec& board);

// The board as a primitive in the frame its pose maps into.
Primitive MakeBoardPrimitive(const ChessboardSpec& board, const BoardPose& frame_from_board);

}  // namespace panicle3d::simulation

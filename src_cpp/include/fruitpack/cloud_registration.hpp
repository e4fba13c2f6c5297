#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace fruitpack {

struct CameraIntrinsics {
  int width = 0, height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
};

enum class OutlierRemoval { None, Radius, Statistical };

struct CloudRegistrationOptions {
  double min_depth = 0.25;    // m: nearer depth is invalid (the sensor's minimum)
  int median_window = 3;      // px: median of the valid depth around each pixel (odd; 1 = off).
                              // Depth noise along the ray otherwise splits a surface over
                              // neighbouring voxels and biases their centroids by mm.
  double max_depth = 3.0;     // m: farther depth is dropped
  double voxel_size = 0.005;  // m; 0 disables the voxel grid
  OutlierRemoval outlier_removal = OutlierRemoval::Radius;
  int outlier_neighbours = 25;     // radius: minimum neighbours; statistical: mean-k
  double outlier_radius = 0.015;   // m (radius filter)
  double outlier_std_ratio = 1.0;  // statistical filter's threshold in standard deviations
};

struct RegisteredCloud {
  std::vector<Eigen::Vector3f> points;  // camera (optical) frame, metres
  std::size_t valid_pixels = 0;         // back-projected before filtering
  std::size_t after_voxel = 0;
  std::string warning;  // non-empty when the input gave no points
};

// Depth image -> filtered point cloud in the camera frame (thesis eq. 3.1): back-projection
// of every valid pixel (0, NaN and out-of-range depth dropped), optionally only inside a
// mask, then a voxel grid (PCL's VoxelGrid) and radius (our hash grid, PCL's criterion) or
// statistical (PCL) outlier removal.
class CloudRegistration {
 public:
  explicit CloudRegistration(CloudRegistrationOptions options = {});
  const CloudRegistrationOptions& options() const { return options_; }
  void setOptions(const CloudRegistrationOptions& options);

  // depth_m: row-major height x width metres. mask (optional): row-major, non-zero = keep.
  // Throws std::invalid_argument on inconsistent sizes or intrinsics.
  RegisteredCloud process(const float* depth_m, const CameraIntrinsics& k, const std::uint8_t* mask = nullptr) const;
  // The same for 16-bit millimetre depth (realsense2_camera's 16UC1).
  RegisteredCloud processMillimetres(const std::uint16_t* depth_mm, const CameraIntrinsics& k,
                                     const std::uint8_t* mask = nullptr) const;

  // Back-projection alone (no filters): every valid pixel.
  std::vector<Eigen::Vector3f> backProject(const float* depth_m, const CameraIntrinsics& k,
                                           const std::uint8_t* mask = nullptr) const;

 private:
  RegisteredCloud filter(std::vector<Eigen::Vector3f> points) const;
  CloudRegistrationOptions options_;
};

// Points with at least `min_neighbours` others within `radius` (PCL's RadiusOutlierRemoval
// criterion, on a hash grid of radius-sized cells: much faster for dense small-radius clouds).
std::vector<Eigen::Vector3f> radiusOutlierFilter(const std::vector<Eigen::Vector3f>& points, double radius,
                                                 int min_neighbours);
// The same criterion as flags, one per point, so that what travels with the points is kept too.
std::vector<bool> radiusInliers(const std::vector<Eigen::Vector3f>& points, double radius, int min_neighbours);

}  // namespace fruitpack

#pragma once
// The intrinsics of one camera as a plain struct. Whoever reads the run's configuration (EuRoC
// sensor.yaml, a Kalibr camchain, a test) fills it; the frontend never reads files itself.

#include <string>
#include <vector>

namespace mdevio {

enum class CameraModelType {
  kPinholeRadtan,  // pinhole + radial-tangential (k1 k2 p1 p2), EuRoC/Kalibr "radtan", OpenCV plumb bob
  kEquidistant,    // pinhole + equidistant fisheye (k1..k4), Kannala-Brandt as Kalibr/OpenCV fisheye
};

struct CameraConfig {
  // "radtan" (also "radial-tangential", "pinhole", "plumb_bob") or "equidistant" (also "fisheye",
  // "kannala-brandt"). Case-insensitive.
  std::string model;
  int width = 0;   // px
  int height = 0;  // px
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // px
  // radtan: k1 k2 p1 p2 (empty allowed for "pinhole": no distortion); equidistant: k1 k2 k3 k4.
  std::vector<double> distortion;
  // Where the values came from (e.g. a yaml path); quoted in error messages, may be empty.
  std::string source;

  // Throws std::invalid_argument naming the source and the offending field.
  void Validate() const;
  // The parsed model; throws like Validate() for an unknown name.
  CameraModelType Type() const;
};

}  // namespace mdevio

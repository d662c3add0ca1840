// InputFromRosbag (vio_input.h) in a build without ROS 1 (MDEVIO_WITH_ROS found no
// librosbag_storage): says so.
#include <stdexcept>

#include "vio_input.h"

namespace mdevio::vio {

VioInput InputFromRosbag(const std::string& bag_path, const VioConfig&, const std::string&) {
  throw std::runtime_error("--bag " + bag_path + ": this build has no ROS 1 bag reader; install "
                           "librosbag-storage-dev and libsensor-msgs-dev (scripts/install_deps.sh) "
                           "and configure again (MDEVIO_WITH_ROS, docs/datasets.md \"ROS bags\")");
}

}  // namespace mdevio::vio

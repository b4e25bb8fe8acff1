#include "calib/solver_logging.h"

#include <glog/logging.h>

namespace avs::calib {

// Only the level: no InitGoogleLogging, which would make glog write log files under /tmp. A
// message below FLAGS_minloglevel is dropped before glog's "Logging before InitGoogleLogging()"
// notice.
void KeepSolverLogsToFatal() { FLAGS_minloglevel = google::GLOG_FATAL; }

}  // namespace avs::calib

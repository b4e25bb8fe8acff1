# avs_calib: AprilTag targets, capture datasets, detection and identification.
# OpenCV, libapriltag and Ceres are linked here and nowhere below.

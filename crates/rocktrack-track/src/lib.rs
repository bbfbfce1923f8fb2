//! rocktrack-track: Nearest-centroid (k-NN) and Hu-shape trackers for rocktrack detections. (Work in progress.)

//! rocktrack-shape: The shape pipeline detector of rocktrack: percentile thresholds, blobs, area filter, outer contours, Hu descriptors. (Work in progress.)

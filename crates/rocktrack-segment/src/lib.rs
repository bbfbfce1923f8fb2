//! rocktrack-segment: Histograms, OpenCV-exact Otsu, percentile (MAT) thresholds, grey conversion, connected components and blob filters. (Work in progress.)

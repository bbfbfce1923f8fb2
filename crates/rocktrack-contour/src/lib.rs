//! rocktrack-contour: Suzuki-Abe border following, raster and polygon moments, Hu invariants and shape distances, OpenCV-identical. (Work in progress.)

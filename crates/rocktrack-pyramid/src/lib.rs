//! rocktrack-pyramid: Convolution, Gaussian and Gabor kernels, OpenCV-exact pyrDown, Gaussian and oriented pyramids, resampling. (Work in progress.)

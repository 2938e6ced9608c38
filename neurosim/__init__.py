"""neurosim: modular neural networks as data, in the style of Promethe."""
import os as _os

# The networks multiply small matrices many times per second: a multi-threaded BLAS spends more time
# waking its threads than computing (a 400 x 300 product: 7.3 ms with 2 threads, 0.6 ms with 1; a
# panorama render slows from 25 to 45 ms beside it). One thread unless the user says otherwise;
# effective when neurosim is imported before numpy (the command line, the tests, the benchmarks).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
# A compressed image (a robot's camera over ROS 2) of at most 2^25 pixels, 32 MB grey, instead of
# OpenCV's 2^30: a PNG of zeros that claims 2^30 pixels is 1 MB and would decode into 1 GB. Read by
# OpenCV when it decodes; effective when neurosim is imported before cv2, as above.
_os.environ.setdefault("OPENCV_IO_MAX_IMAGE_PIXELS", str(2 ** 25))

__version__ = "0.1.0"

# Test support: the independent ground truth (Embree) used by tests and benchmarks.
fv_library(fv_test_support
  SOURCES support/RayCastReference.cpp
  PUBLIC_DEPS fv_stage fv_image embree TBB::tbb)

fv_executable(fv-reference SOURCES bench/fv_reference.cpp DEPS fv_test_support CLI11::CLI11)

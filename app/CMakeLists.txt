# The farvoxels executable: window, main loop, input, headless bench mode. The frame
# driver is a library so the benchmarks and tests drive frames exactly as it does.
fv_library(fv_app
  SOURCES FrameDriver.cpp HeadlessRun.cpp ProgressLine.cpp StopOnSignal.cpp GlContext.cpp GlWindow.cpp EglContext.cpp OrbitController.cpp
  PUBLIC_DEPS fv_render fv_scene glfw
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_include_directories(fv_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

fv_executable(farvoxels SOURCES main.cpp DEPS fv_app CLI11::CLI11)

# The runtime library, one static target per part. core and format are free of GL and
# are all that preprocess/ links.
fv_library(fv_core
  SOURCES core/Error.cpp core/ProcessStats.cpp core/AtomicFile.cpp core/TempFile.cpp
  PUBLIC_DEPS Threads::Threads)
target_include_directories(fv_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

fv_library(fv_format
  SOURCES format/Checksum.cpp format/PayloadCodec.cpp format/TreeIndex.cpp format/ForestManifest.cpp
          format/ForestFiles.cpp
  PUBLIC_DEPS fv_core glm::glm
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

# Image files (PNG through stb, OpenEXR): frame export, references, tests.
fv_library(fv_image
  SOURCES image/Image.cpp image/ImageMetrics.cpp
  PUBLIC_DEPS fv_core glm::glm
  PRIVATE_DEPS OpenEXR::OpenEXR PkgConfig::STB)

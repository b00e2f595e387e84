# Every dependency comes from Debian 12's packages (scripts/install-deps.sh) or from a user's
# own LibTorch (set Torch_DIR or CMAKE_PREFIX_PATH to it).

find_package(Torch REQUIRED)
# TORCH_CXX_FLAGS carries the C++ ABI flag that LibTorch was built with.
set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS} ${TORCH_CXX_FLAGS}")

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs photo calib3d ximgproc)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
# FAISS's config needs OpenMP's targets to exist first.
find_package(OpenMP REQUIRED)
# FAISS (optional): the faiss_* retrieval backends. retrieval/ links it and defines
# DUL_HAVE_FAISS; without it those backends report "not built with FAISS".
find_package(faiss QUIET)
if(TARGET faiss)
  set(DUL_HAVE_FAISS ON)
  # Debian's libfaiss.a is built by g++ -fopenmp (GNU OpenMP's ABI), as is LibTorch, which
  # already loads libgomp. Under clang, FAISS's OpenMP::OpenMP_CXX would add LLVM's libomp: a
  # second OpenMP runtime (and thread pool) in the process. Link libgomp instead.
  find_library(DUL_GOMP_LIBRARY NAMES libgomp.so.1)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND DUL_GOMP_LIBRARY)
    get_target_property(_dul_faiss_libs faiss INTERFACE_LINK_LIBRARIES)
    list(TRANSFORM _dul_faiss_libs REPLACE "OpenMP::OpenMP_CXX" "${DUL_GOMP_LIBRARY}")
    set_target_properties(faiss PROPERTIES INTERFACE_LINK_LIBRARIES "${_dul_faiss_libs}")
  endif()
  message(STATUS "FAISS found: the faiss_flat, faiss_ivf and faiss_hnsw retrieval backends are built")
else()
  set(DUL_HAVE_FAISS OFF)
  message(STATUS "FAISS not found: the faiss_* retrieval backends will be unavailable (install libfaiss-dev)")
endif()
if(DUL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(DUL_BUILD_BENCH)
  find_package(benchmark QUIET)
endif()

# c10d's Gloo backend: its headers include gloo's, and are guarded by USE_C10D_GLOO.
find_path(DUL_GLOO_INCLUDE gloo/algorithm.h)
if(DUL_GLOO_INCLUDE)
  set(DUL_HAVE_GLOO ON)
else()
  set(DUL_HAVE_GLOO OFF)
  message(STATUS "gloo headers not found: distributed training will be unavailable")
endif()

# PCL (RANSAC ground plane). Its config drags in VTK and Boost; only geometry/ uses it.
find_package(PCL 1.12 REQUIRED COMPONENTS common sample_consensus segmentation)

# Every dependency comes from Debian 12's or 13's packages (scripts/install-deps.sh) or from a user's
# own LibTorch (set Torch_DIR or CMAKE_PREFIX_PATH to it).

find_package(Torch REQUIRED)
# TORCH_CXX_FLAGS carries the C++ ABI flag that LibTorch was built with. Every other C++ library
# here (OpenCV, yaml-cpp, fmt, ...) comes from Debian with the C++11 ABI, so a LibTorch of the
# old ABI (pre-2.7 PyTorch wheels, the "pre-cxx11" archives) cannot link with them: say so now
# rather than with a thousand undefined std::string symbols at link time.
if(TORCH_CXX_FLAGS MATCHES "_GLIBCXX_USE_CXX11_ABI=0")
  message(FATAL_ERROR "The LibTorch at ${Torch_DIR} is built with the pre-C++11 ABI "
          "(-D_GLIBCXX_USE_CXX11_ABI=0); dul's other libraries use the C++11 ABI. Use the "
          "cxx11-abi LibTorch archive, or a PyTorch >= 2.7 wheel (docs/building.md).")
endif()
set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS} ${TORCH_CXX_FLAGS}")
# Which LibTorch this build uses: several can be installed (Debian's, an archive, a wheel's).
if(TORCH_CUDA_LIBRARIES OR TARGET torch_cuda)
  set(DUL_TORCH_CUDA ON)
  # Read by core/torch_compat.cc (the CUDA caching allocator's statistics).
  add_compile_definitions(DUL_TORCH_CUDA=1)
  set(_dul_cuda_version "${CUDAToolkit_VERSION}")
  if(NOT _dul_cuda_version)
    set(_dul_cuda_version "${CUDA_VERSION}")
  endif()
  set(_dul_torch_cuda "with CUDA ${_dul_cuda_version}")
else()
  set(DUL_TORCH_CUDA OFF)
  set(_dul_torch_cuda "CPU only")
endif()
get_filename_component(_dul_torch_dir "${Torch_DIR}" REALPATH)
message(STATUS "LibTorch ${Torch_VERSION} (${_dul_torch_cuda}) from ${_dul_torch_dir}")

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

# Debian's FAISS and PCL are built by g++ -fopenmp (GNU OpenMP's ABI), as is LibTorch, which
# already loads libgomp. Their OpenMP::OpenMP_CXX would, under clang, add LLVM's libomp: a second
# OpenMP runtime (and thread pool) in the process; and its -fopenmp=libomp would reach only the
# targets that link them, which clang 19 refuses to mix with a precompiled header built without
# it. dul's own sources have no OpenMP pragmas: OpenMP::OpenMP_CXX becomes libgomp, no flags.
# (After every find_package that may look for OpenMP again: FindOpenMP resets the target.)
find_library(DUL_GOMP_LIBRARY NAMES libgomp.so.1)
if(DUL_GOMP_LIBRARY AND TARGET OpenMP::OpenMP_CXX)
  set_target_properties(OpenMP::OpenMP_CXX PROPERTIES INTERFACE_COMPILE_OPTIONS "" INTERFACE_LINK_LIBRARIES "${DUL_GOMP_LIBRARY}")
endif()

# Every dependency comes from Debian 12's or 13's packages (scripts/install-deps.sh) or from a user's
# own LibTorch (set Torch_DIR or CMAKE_PREFIX_PATH to it).

# TorchConfig finds its Caffe2 targets with find_dependency(Caffe2 PATHS <its own folder>), and
# CMake searches its default prefixes before PATHS: with Debian's libtorch-dev installed, a wheel's
# or an archive's Torch_DIR got Debian's Caffe2 targets, i.e. Debian's headers and libraries under
# the other LibTorch's name (seen with the 2.16 wheel). The Caffe2 beside Torch_DIR is the one.
if(Torch_DIR AND EXISTS "${Torch_DIR}/../Caffe2/Caffe2Config.cmake")
  get_filename_component(_dul_caffe2_dir "${Torch_DIR}/../Caffe2" ABSOLUTE)
  set(Caffe2_DIR "${_dul_caffe2_dir}" CACHE PATH "Caffe2's CMake folder, beside Torch_DIR" FORCE)
endif()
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
  # Read by core/runtime/torch_compat.cc (the CUDA caching allocator's statistics).
  add_compile_definitions(DUL_TORCH_CUDA=1)
  set(_dul_cuda_version "${CUDAToolkit_VERSION}")
  if(NOT _dul_cuda_version)
    set(_dul_cuda_version "${CUDA_VERSION}")
  endif()
  set(_dul_torch_cuda "with CUDA ${_dul_cuda_version}")
  # A wheel records the CUDA it was built with in torch/version.py; the toolkit found here may be
  # an older minor version (docs/building.md), so both are named.
  if(EXISTS "${TORCH_INSTALL_PREFIX}/version.py")
    file(STRINGS "${TORCH_INSTALL_PREFIX}/version.py" _dul_wheel_cuda_line REGEX "^cuda[^=]*= *'[0-9.]+'")
    if(_dul_wheel_cuda_line MATCHES "'([0-9.]+)'")
      set(_dul_torch_cuda "with CUDA ${CMAKE_MATCH_1}; compiled with the CUDA ${_dul_cuda_version} toolkit")
    endif()
  endif()
else()
  set(DUL_TORCH_CUDA OFF)
  set(_dul_torch_cuda "CPU only")
endif()
# A PyPI wheel's CUDA libraries live beside torch/ in site-packages/nvidia/*/lib, and its
# libtorch_cuda finds them through its own RPATH. The link line's rpath names the CUDA toolkit's
# folder first, whose libnccl.so.2 (and libcudart.so.13) can be older than the wheel's: ld then
# resolved libtorch_cuda's NCCL 2.32 symbols against the toolkit's NCCL and failed. The wheel's
# folders go first, at link time and at run time.
file(GLOB _dul_wheel_cuda_libs LIST_DIRECTORIES true "${TORCH_INSTALL_PREFIX}/../nvidia/*/lib")
if(DUL_TORCH_CUDA AND _dul_wheel_cuda_libs)
  list(JOIN _dul_wheel_cuda_libs ":" _dul_wheel_cuda_path)
  add_link_options("LINKER:-rpath-link,${_dul_wheel_cuda_path}" "LINKER:-rpath,${_dul_wheel_cuda_path}")
  message(STATUS "LibTorch's CUDA libraries from the wheel: ${_dul_wheel_cuda_path}")
endif()
get_filename_component(_dul_torch_dir "${Torch_DIR}" REALPATH)
message(STATUS "LibTorch ${Torch_VERSION} (${_dul_torch_cuda}) from ${_dul_torch_dir}")

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs photo calib3d ximgproc xphoto)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
# A PyTorch wheel ships its own fmt headers (the 2.16 wheel: fmt 12) in <torch>/include, which
# comes before /usr/include, so <fmt/...> would be the wheel's while spdlog and libfmt are
# Debian's (fmt 9): spdlog stops compiling. The system fmt goes first through a folder that holds
# only it; LibTorch's own inline headers that include fmt (c10d's logging) then read fmt 9, and
# its compiled copy of fmt stays inside libtorch.
if(EXISTS "${TORCH_INSTALL_PREFIX}/include/fmt")
  get_target_property(_dul_fmt_includes fmt::fmt INTERFACE_INCLUDE_DIRECTORIES)
  find_path(_dul_fmt_root fmt/core.h HINTS ${_dul_fmt_includes} NO_CMAKE_PATH NO_CMAKE_ENVIRONMENT_PATH)
  if(_dul_fmt_root AND NOT _dul_fmt_root STREQUAL "${TORCH_INSTALL_PREFIX}/include")
    set(_dul_fmt_shadow "${CMAKE_BINARY_DIR}/system-fmt")
    file(MAKE_DIRECTORY "${_dul_fmt_shadow}")
    file(CREATE_LINK "${_dul_fmt_root}/fmt" "${_dul_fmt_shadow}/fmt" SYMBOLIC)
    get_target_property(_dul_torch_includes torch INTERFACE_INCLUDE_DIRECTORIES)
    set_target_properties(torch PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_dul_fmt_shadow};${_dul_torch_includes}")
    message(STATUS "LibTorch ships fmt headers: ${_dul_fmt_root}/fmt (fmt ${fmt_VERSION}) goes before them")
  endif()
endif()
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

# PCL (RANSAC ground plane). Its config drags in VTK and Boost; only geometry/ uses it. The tests
# also link segmentation: its SACSegmentation is what geometry/ground_plane.cc's RANSAC is checked against.
find_package(PCL 1.12 REQUIRED COMPONENTS common sample_consensus segmentation)
# COLMAP keeps its matches in SQLite: stage 1 reads which views they join (geometry/colmap_database.h).
find_package(SQLite3 REQUIRED)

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

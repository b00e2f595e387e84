# Compiler launcher, warnings and sanitizers shared by every target.

find_program(DUL_CCACHE ccache)
if(DUL_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  # pch_defines/time_macros: ccache may reuse objects built with the precompiled header.
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
      "CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime" ${DUL_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${DUL_CCACHE})
endif()

set(DUL_WARNINGS -Wall -Wextra -Wno-unused-parameter)
option(DUL_WERROR "Treat warnings of dul's own sources as errors (the strict preset)" OFF)
if(DUL_WERROR)
  list(APPEND DUL_WARNINGS -Werror)
endif()

if(DUL_SANITIZE)
  string(REPLACE ";" "," _dul_san "${DUL_SANITIZE}")
  add_compile_options(-fsanitize=${_dul_san} -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=${_dul_san})
endif()

# cairn_warnings(<target>): the project's warning set, PRIVATE so that consumers never inherit it.
function(cairn_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                              -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual
                              -Wformat=2 -Wimplicit-fallthrough>)
endfunction()

# cairn_library(<name> SOURCES ... [DEPS ...]): a library cairn_<name> with include/ public.
function(cairn_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(cairn_${name} ${ARG_SOURCES})
  add_library(cairn::${name} ALIAS cairn_${name})
  target_include_directories(cairn_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(cairn_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  cairn_warnings(cairn_${name})
endfunction()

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

# cairn_stateless_service(<name> BINARY <exe> CORE <targets...>): a stateless service folder, its
# request/reply conversion (convert.cpp, library cairn_<name>_convert, testable alone) over the
# core, and the service binary (main.cpp) on the mesh.
function(cairn_stateless_service name)
  cmake_parse_arguments(ARG "" "BINARY" "CORE" ${ARGN})
  add_library(cairn_${name}_convert convert.cpp)
  target_include_directories(cairn_${name}_convert PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(cairn_${name}_convert PUBLIC ${ARG_CORE} cairn::proto)
  cairn_warnings(cairn_${name}_convert)
  add_executable(${ARG_BINARY} main.cpp)
  target_link_libraries(${ARG_BINARY} PRIVATE cairn_${name}_convert cairn::mesh spdlog::spdlog CLI11::CLI11)
  cairn_warnings(${ARG_BINARY})
endfunction()

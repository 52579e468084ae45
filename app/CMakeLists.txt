# The koi program only wires the libraries together. Each subcommand lives in its own
# cmd_<name>.cpp defining `void register_<name>(CLI::App&)`; the list is generated so that
# stages can add commands without editing a shared file.
file(GLOB KOI_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
list(SORT KOI_CMD_SOURCES)
set(KOI_CMD_DECLS "")
set(KOI_CMD_CALLS "")
foreach(src IN LISTS KOI_CMD_SOURCES)
  get_filename_component(stem ${src} NAME_WE)
  string(REPLACE "cmd_" "" name ${stem})
  string(APPEND KOI_CMD_DECLS "void register_${name}(CLI::App&);\n")
  string(APPEND KOI_CMD_CALLS "  register_${name}(app);\n")
endforeach()
configure_file(commands.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/koi_commands.hpp @ONLY)

add_executable(koi main.cpp cli_common.cpp pipeline.cpp video_folder.cpp ${KOI_CMD_SOURCES})
target_include_directories(koi PRIVATE ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(koi PRIVATE KOI_VERSION="${PROJECT_VERSION}" KOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# Link every stage library that exists.
foreach(m IN LISTS KOI_MODULES)
  if(TARGET koi_${m})
    target_link_libraries(koi PRIVATE koi_${m})
  endif()
endforeach()
target_link_libraries(koi PRIVATE CLI11::CLI11 OpenSSL::Crypto)

# The live view: a run directory as JSON (RunView) and served over HTTP with its
# page (LiveServer, cpp-httplib in one .cpp). Reads files only: no DDS here.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

set(web_files index.html view.js view.css)
set(web_sources)
foreach(f IN LISTS web_files)
  list(APPEND web_sources ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
endforeach()
set(web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${web_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${web_cpp} "-DFILES=${web_files}" -DBASE=${CMAKE_CURRENT_SOURCE_DIR}/web
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${web_sources} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_assets.cmake
  COMMENT "Embedding the live view's page"
  VERBATIM)

cbtrl_add_library(cbtrl_view
  SOURCES src/run_view.cpp src/live_server.cpp ${web_cpp}
  PUBLIC_DEPS nlohmann_json::nlohmann_json
  PRIVATE_DEPS cbtrl::training cbtrl::io PkgConfig::CPP_HTTPLIB)
target_include_directories(cbtrl_view PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(cbtrl::view ALIAS cbtrl_view)

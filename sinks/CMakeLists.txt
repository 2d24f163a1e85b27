# Event output sinks: consume the streaming segmenter's events (stdout, log file, TCP, OSC); the
# core never depends on them.
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only Asio; kept out of the public headers (pimpl)

file(GLOB mocapseg_sinks_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mocapseg_sinks STATIC ${mocapseg_sinks_sources})
add_library(mocapseg::sinks ALIAS mocapseg_sinks)
target_include_directories(mocapseg_sinks PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapseg_sinks PUBLIC mocapseg::core Threads::Threads PRIVATE Boost::headers)
mocapseg_warnings(mocapseg_sinks)

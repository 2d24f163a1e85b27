# The live runtime: a driver's frames -> SPSC ring -> segmenter thread -> event fan-out. It knows
# neither which driver feeds it nor which sinks listen.
add_library(mocapseg_runtime STATIC src/live_session.cpp)
add_library(mocapseg::runtime ALIAS mocapseg_runtime)
target_include_directories(mocapseg_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapseg_runtime PUBLIC mocapseg::core mocapseg::sinks Threads::Threads)
mocapseg_warnings(mocapseg_runtime)

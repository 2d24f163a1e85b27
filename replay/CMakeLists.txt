# The replay room: plays a recorded take (ASF/AMC or BVH) as a live source on its own thread.
add_library(mocapseg_replay STATIC src/replay_driver.cpp)
add_library(mocapseg::replay ALIAS mocapseg_replay)
target_include_directories(mocapseg_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapseg_replay PUBLIC mocapseg::core Threads::Threads)
mocapseg_warnings(mocapseg_replay)

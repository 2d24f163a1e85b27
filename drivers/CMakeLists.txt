# Live capture drivers: turn hardware and capture-software streams into the core's Frames.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)

add_library(mocapseg_drivers STATIC src/usb_devices.cpp)
add_library(mocapseg::drivers ALIAS mocapseg_drivers)
target_include_directories(mocapseg_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapseg_drivers PUBLIC mocapseg::core PRIVATE PkgConfig::LIBUSB)
mocapseg_warnings(mocapseg_drivers)

# A project of a magcal user, outside magcal's build: it finds the installed client
# library as any station program would (libmagcal-client-dev), with find_package.
#   cmake -S tests/consumer -B /tmp/consumer && cmake --build /tmp/consumer
# magcal-consumer links the shared library (magcal::client), magcal-consumer-static the
# static one (magcal::client_static). build-with-pkg-config.sh builds the same program
# with pkg-config and no CMake.
cmake_minimum_required(VERSION 3.25)
project(magcal_consumer LANGUAGES CXX)

find_package(magcal 0.1 CONFIG REQUIRED COMPONENTS client)

# One compilation, two links (the headers are the same for both libraries).
add_library(consumer_main OBJECT consumer.cc)
target_link_libraries(consumer_main PRIVATE magcal::client)

add_executable(magcal-consumer $<TARGET_OBJECTS:consumer_main>)
target_link_libraries(magcal-consumer PRIVATE magcal::client)

add_executable(magcal-consumer-static $<TARGET_OBJECTS:consumer_main>)
target_link_libraries(magcal-consumer-static PRIVATE magcal::client_static)

# biax_imageio: JPEG and PNG through libjpeg-turbo and libpng; every other format and videos
# through OpenCV's imgcodecs/videoio in the plugin libbiax_opencv_io.so, dlopen()ed on first use
# (see include/biax/imageio/image_io.h for why the executable does not link them).
find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
add_library(biax_imageio src/image_io.cpp src/jpeg_codec.cpp src/png_codec.cpp src/plugin_loader.cpp src/rotation_colours.cpp)
target_include_directories(biax_imageio PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(biax_imageio SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_imageio PUBLIC biax_common opencv_core PRIVATE opencv_imgproc JPEG::JPEG PNG::PNG ${CMAKE_DL_LIBS})
target_compile_definitions(biax_imageio PRIVATE BIAX_PLUGIN_BUILD_DIR="${PROJECT_BINARY_DIR}")

# The plugin sits beside the biax executable (the build root), where the loader looks first.
add_library(biax_opencv_io MODULE plugin/opencv_io_plugin.cpp)
target_include_directories(biax_opencv_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_opencv_io PRIVATE opencv_core opencv_imgcodecs opencv_videoio)
set_target_properties(biax_opencv_io PROPERTIES PREFIX "lib" OUTPUT_NAME biax_opencv_io
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR} CXX_VISIBILITY_PRESET hidden)
add_dependencies(biax_imageio biax_opencv_io)

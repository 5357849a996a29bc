# Figures and run logs: a small raster canvas, line plots and 2-D maps (libpng in
# one .cpp), and TensorBoard scalar event files.
find_package(PNG REQUIRED)
cbtrl_add_library(cbtrl_report
  SOURCES src/canvas.cpp src/font.cpp src/png_writer.cpp src/line_plot.cpp src/tensorboard.cpp
  PRIVATE_DEPS PNG::PNG)
add_library(cbtrl::report ALIAS cbtrl_report)

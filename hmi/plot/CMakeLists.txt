# plot/: `aalr plot RUN_DIR`, the run folder's CSVs as gnuplot PNGs (gnuplot runs as a
# child; Debian gnuplot-nox). plot_internal.h is for these files and tests/hmi/plot only.
add_library(aalr_hmi_plot STATIC plot.c plot_csv.c plot_data.c plot_figs.c plot_gp.c)
target_include_directories(aalr_hmi_plot PUBLIC .)
target_link_libraries(aalr_hmi_plot PRIVATE aalr_common PUBLIC m)

# logger/: the run folders (telemetry.csv, events.log, trials.csv, meta.json) drained
# from RT's telemetry ring through io_uring, or pwrite where io_uring is refused.
# shm for the records and the ring; script's header for the trial record only.
pkg_check_modules(URING REQUIRED IMPORTED_TARGET liburing)
add_library(sup_logger STATIC logger.c logger_run.c logger_fmt.c logger_meta.c logger_resume.c
            logger_uring.c logger_pwrite.c)
target_include_directories(sup_logger PUBLIC .
                           PRIVATE ${PROJECT_SOURCE_DIR}/supervisor/script)
target_link_libraries(sup_logger PUBLIC aalr_abi aalr_ring
                      PRIVATE aalr_seq aalr_common PkgConfig::URING PkgConfig::JANSSON)

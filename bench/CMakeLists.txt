# Benchmarks: plain programs printing one JSON object per measurement.
add_executable(lcgi_bench_cuts cuts_bench.cpp)
target_link_libraries(lcgi_bench_cuts PRIVATE lcgi TBB::tbb)
target_compile_options(lcgi_bench_cuts PRIVATE ${LCGI_WARNINGS} ${LCGI_ARCH_FLAGS})

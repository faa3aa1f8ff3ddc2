// Memory of the precomputed visibility (thesis §3.5): the raw bit matrix, the thesis' compression
// (base vectors + XOR deltas, bit-block compressed) and CRoaring (per row, or the same deltas).
#include <bit>
#include <cmath>

#include "lcgi/app/experiments_sections.h"
#include "lcgi/precompute/visibilitycompression.h"

namespace lcgi::app::exp {

namespace {

std::string Mib(uint64_t bytes) {
  return Fixed(static_cast<double>(bytes) / (1 << 20), 2);
}

std::string RatioOf(uint64_t raw, uint64_t packed) {
  return packed ? Fixed(static_cast<double>(raw) / static_cast<double>(packed), 1) + "x" : "-";
}

}  // namespace

void RunMemory(Context& ctx) {
  const Plan& p = ctx.plan;
  ctx.Md("## Memory: the visibility bits (§3.5)\n");
  ctx.Md("One bit per point and VPL (" + Num(p.points) +
         " points requested). Raw: the bit matrix in memory; thesis: base vectors within Hamming "
         "distance h plus bit-block compressed XOR deltas, h and the block size chosen "
         "automatically (what the cache file stores); Roaring rows: one run-optimised CRoaring "
         "bitmap per point; Roaring deltas: the thesis' clustering with CRoaring deltas. Decode: "
         "CPU time to rebuild the whole bit matrix.\n");
  CsvWriter csv(
      ctx.Csv("memory"),
      {"scene", "vpls", "points", "set_fraction", "raw_bytes", "thesis_bytes", "thesis_bases",
       "thesis_h", "thesis_block_bits", "roaring_rows_bytes", "roaring_deltas_bytes",
       "cache_file_bytes", "thesis_compress_cpu_ms", "thesis_decode_cpu_ms",
       "roaring_rows_compress_cpu_ms", "roaring_rows_decode_cpu_ms",
       "roaring_deltas_compress_cpu_ms", "roaring_deltas_decode_cpu_ms"});
  ctx.Md(
      "| scene | VPLs | bits set | raw MiB | thesis MiB (ratio) | bases, h, block | Roaring rows "
      "MiB (ratio) | Roaring deltas MiB (ratio) | decode ms: thesis / Roaring rows / deltas |");
  ctx.Md("|---|---|---|---|---|---|---|---|---|");
  for (const std::string& name : p.memoryScenes) {
    if (!ctx.workspace->Get(name)) {
      ctx.Md("| " + name + " | skipped: " + ctx.workspace->SkipReason(name) + " | | | | | | | |");
      continue;
    }
    for (uint32_t m : p.memoryVpls) {
      auto pre = ctx.workspace->Pre(name, p.points, m);
      const BitMatrix& vis = pre->visibility;
      uint64_t ones = 0;
      for (uint64_t w : vis.words()) ones += static_cast<uint64_t>(std::popcount(w));
      const double fraction =
          static_cast<double>(ones) / std::max(1.0, static_cast<double>(vis.rows()) * vis.cols());
      const uint64_t raw = uint64_t{vis.rows()} * vis.stride() * 8;
      Stopwatch w;
      const CompressedVisibility thesis = CompressedVisibility::Compress(vis);
      const double thesisCompress = w.CpuMs();
      w.Restart();
      (void)thesis.Decode();
      const double thesisDecode = w.CpuMs();
      w.Restart();
      const RoaringVisibility rows =
          RoaringVisibility::Compress(vis, RoaringVisibility::Mode::kRows);
      const double rowsCompress = w.CpuMs();
      w.Restart();
      (void)rows.Decode();
      const double rowsDecode = w.CpuMs();
      w.Restart();
      const RoaringVisibility deltas =
          RoaringVisibility::Compress(vis, RoaringVisibility::Mode::kDeltas);
      const double deltasCompress = w.CpuMs();
      w.Restart();
      (void)deltas.Decode();
      const double deltasDecode = w.CpuMs();
      const fs::path cache = ctx.workspace->CachePath(name, p.points, m);
      const uint64_t fileBytes = fs::exists(cache) ? fs::file_size(cache) : 0;
      csv.Row({name, Num(vis.cols()), Num(vis.rows()), Num(fraction, 4), Num(raw),
               Num(thesis.SizeInBytes()), Num(thesis.baseCount()), Num(thesis.maxDistance()),
               Num(thesis.blockBits()), Num(rows.SizeInBytes()), Num(deltas.SizeInBytes()),
               Num(fileBytes), Num(thesisCompress, 4), Num(thesisDecode, 4), Num(rowsCompress, 4),
               Num(rowsDecode, 4), Num(deltasCompress, 4), Num(deltasDecode, 4)});
      ctx.Md("| " + name + " | " + Num(vis.cols()) + " | " + Fixed(100 * fraction, 1) + "% | " +
             Mib(raw) + " | " + Mib(thesis.SizeInBytes()) + " (" +
             RatioOf(raw, thesis.SizeInBytes()) + ") | " + Num(thesis.baseCount()) + ", " +
             Num(thesis.maxDistance()) + ", " + Num(thesis.blockBits()) + " | " +
             Mib(rows.SizeInBytes()) + " (" + RatioOf(raw, rows.SizeInBytes()) + ") | " +
             Mib(deltas.SizeInBytes()) + " (" + RatioOf(raw, deltas.SizeInBytes()) + ") | " +
             Fixed(thesisDecode, 0) + " / " + Fixed(rowsDecode, 0) + " / " +
             Fixed(deltasDecode, 0) + " |");
      Log("memory %s %u VPLs: raw %s MiB, thesis %s MiB, Roaring %s / %s MiB", name.c_str(),
          vis.cols(), Mib(raw).c_str(), Mib(thesis.SizeInBytes()).c_str(),
          Mib(rows.SizeInBytes()).c_str(), Mib(deltas.SizeInBytes()).c_str());
    }
  }
  csv.Close();
  ctx.Md("");
}

}  // namespace lcgi::app::exp

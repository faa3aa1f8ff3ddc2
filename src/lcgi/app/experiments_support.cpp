#include "lcgi/app/experiments_support.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string_view>

#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

namespace lcgi::app::exp {

// ---- timing ----

double ProcessCpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void Stopwatch::Restart() {
  wall_ = std::chrono::steady_clock::now();
  cpu_ = ProcessCpuSeconds();
}

double Stopwatch::WallMs() const {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_)
      .count();
}

double Stopwatch::CpuMs() const {
  return 1e3 * (ProcessCpuSeconds() - cpu_);
}

// ---- the per-frame stage ----

namespace {

const GiOptions& Explicit(const GiOptions& options) {
  if (options.method == GiMethod::kAuto)
    throw Error("experiments: TimedPipeline needs an explicit method");
  return options;
}

}  // namespace

TimedPipeline::TimedPipeline(const RayTracer& tracer, const Precomputed& pre,
                             const GiOptions& options)
    : pipeline_(tracer, pre, Explicit(options)) {}

FrameTimes TimedPipeline::Update(std::span<const Light> lights) {
  GiFrameStats s;
  pipeline_.UpdateLighting(lights, &s);
  FrameTimes t;
  t.vpl = {s.vplMs, s.vplCpuMs};
  t.tree = {s.treeMs, s.treeCpuMs};
  t.cuts = RerunCuts(1);
  t.meanCut = meanCut_;
  return t;
}

StageTime TimedPipeline::RerunCuts(int repeat) {
  StageTime best{0, INFINITY};
  for (int r = 0; r < std::max(1, repeat); ++r) {
    GiFrameStats s;
    pipeline_.ComputeIrradiance(&s);
    meanCut_ = s.meanCut;
    if (s.cutsCpuMs < best.cpu) best = {s.cutsMs, s.cutsCpuMs};
  }
  return best;
}

RelativeErrors RelativeError(std::span<const Rgb> e, std::span<const Rgb> ref) {
  double mean = 0;
  for (const Rgb& r : ref) mean += r.Luminance();
  mean /= static_cast<double>(std::max<size_t>(1, ref.size()));
  std::vector<double> err;
  for (size_t j = 0; j < ref.size(); ++j) {
    const double r = ref[j].Luminance();
    if (r > 1e-3 * mean) err.push_back(std::abs(e[j].Luminance() - r) / r);
  }
  if (err.empty()) return {};
  double sum = 0;
  for (double x : err) sum += x;
  std::sort(err.begin(), err.end());
  return {sum / static_cast<double>(err.size()),
          err[std::min(err.size() - 1, err.size() * 99 / 100)]};
}

// ---- files ----

void WriteTextFile(const fs::path& path, const std::string& text) {
  const fs::path tmp = TemporaryPath(path.string());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error(path.string() + ": cannot write the file");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path.string() + ": cannot rename the temporary file: " + ec.message());
  }
}

CsvWriter::CsvWriter(const fs::path& path, std::vector<std::string> header)
    : path_(path), columns_(header.size()) {
  Row(header);
  rows_ = 0;
}

CsvWriter::~CsvWriter() {
  try {
    Close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lcgi: %s\n", e.what());
  }
}

void CsvWriter::Row(const std::vector<std::string>& cells) {
  if (cells.size() != columns_)
    throw Error(path_.string() + ": row of " + std::to_string(cells.size()) + " cells, header of " +
                std::to_string(columns_));
  for (size_t i = 0; i < cells.size(); ++i) {
    if (i) text_ += ',';
    const bool quote = cells[i].find_first_of(",\"\n") != std::string::npos;
    if (!quote) {
      text_ += cells[i];
      continue;
    }
    text_ += '"';
    for (char c : cells[i]) text_ += c == '"' ? std::string("\"\"") : std::string(1, c);
    text_ += '"';
  }
  text_ += '\n';
  ++rows_;
}

void CsvWriter::Close() {
  if (closed_) return;
  closed_ = true;
  WriteTextFile(path_, text_);
}

std::string Num(double v, int digits) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  if (v == std::round(v) && std::abs(v) < 1e15)
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  else
    std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}

std::string Fixed(double v, int decimals) {
  if (!std::isfinite(v)) return Num(v);
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

// ---- external programs ----

std::string FindOnPath(const std::string& program) {
  if (program.find('/') != std::string::npos)
    return ::access(program.c_str(), X_OK) == 0 ? program : "";
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    const std::string candidate = dir + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

int RunProgram(const std::vector<std::string>& argv, const fs::path& cwd, const fs::path& log) {
  if (argv.empty()) return -1;
  const std::string exe = FindOnPath(argv[0]);
  if (exe.empty()) return -1;
  std::vector<std::string> args = argv;
  std::vector<char*> cargs;
  for (std::string& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  const std::string dir = cwd.string(), logPath = log.string();
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(logPath.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (in < 0 || out < 0 || ::chdir(dir.c_str()) != 0) ::_exit(127);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(out, 2);
    ::execv(exe.c_str(), cargs.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string GpString(const std::string& text) {
  std::string s = "'";
  for (char c : text) s += c == '\'' ? std::string("''") : std::string(1, c);
  return s + "'";
}

Plotter::Plotter(fs::path scripts, fs::path out)
    : scripts_(std::move(scripts)), out_(std::move(out)) {
  gnuplot_ = FindOnPath("gnuplot");
  scriptsFound_ = fs::is_directory(scripts_);
  if (gnuplot_.empty()) {
    description_ = "gnuplot not found on PATH: no plots (the CSV tables are written)";
    return;
  }
  if (!scriptsFound_) {
    description_ = "plot scripts not found in " + scripts_.string() +
                   " (--scripts): no plots (the CSV tables are written)";
    return;
  }
  const fs::path log = out_ / "plots" / "gnuplot-version.txt";
  std::error_code ec;
  fs::remove(log, ec);
  if (RunProgram({gnuplot_, "--version"}, out_, log) == 0) {
    std::ifstream in(log);
    std::getline(in, description_);
  }
  fs::remove(log, ec);
  if (description_.empty()) description_ = "gnuplot";
}

std::string Plotter::Plot(const std::string& script, const std::string& name,
                          const std::vector<std::pair<std::string, std::string>>& variables) {
  if (!available()) return "";
  const fs::path templ = scripts_ / (script + ".gp");
  std::ifstream in(templ, std::ios::binary);
  if (!in) {
    notes_.push_back(name + ": plot script " + templ.string() + " not found");
    return "";
  }
  std::stringstream body;
  body << in.rdbuf();
  std::string text = "# Written by `lcgi experiments` from " + templ.filename().string() +
                     "; re-plot with: cd <out> && gnuplot plots/" + name + ".gp\n";
  text += "outfile = " + GpString("plots/" + name + ".png") + "\n";
  for (const auto& [k, v] : variables) text += k + " = " + v + "\n";
  text += body.str();
  const fs::path gp = out_ / "plots" / (name + ".gp");
  WriteTextFile(gp, text);
  const fs::path log = out_ / "plots" / (name + ".log");
  std::error_code ec;
  fs::remove(log, ec);
  const fs::path png = out_ / "plots" / (name + ".png");
  const int rc = RunProgram({gnuplot_, "plots/" + name + ".gp"}, out_, log);
  if (rc != 0 || !fs::exists(png)) {
    notes_.push_back(name + ": gnuplot failed (exit " + std::to_string(rc) + "), see plots/" +
                     name + ".log");
    return "";
  }
  if (fs::exists(log) && fs::file_size(log) == 0) fs::remove(log, ec);
  return "plots/" + name + ".png";
}

// ---- scenes and pre-processes ----

namespace {
const auto kStart = std::chrono::steady_clock::now();
}

void Log(const char* format, ...) {
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - kStart).count();
  char buf[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof(buf), format, args);
  va_end(args);
  std::fprintf(stderr, "[lcgi experiments %7.1f s] %s\n", s, buf);
  std::fflush(stderr);
}

Workspace::Workspace(fs::path cacheDir, std::string meshDir, bool verbose)
    : cacheDir_(std::move(cacheDir)), meshDir_(std::move(meshDir)), verbose_(verbose) {
  fs::create_directories(cacheDir_);
}

const Workspace::Loaded* Workspace::Get(const std::string& name) {
  if (auto it = scenes_.find(name); it != scenes_.end()) return it->second.get();
  if (skipped_.count(name)) return nullptr;
  try {
    SceneLoadOptions o;
    o.meshDir = meshDir_;
    auto loaded = std::make_unique<Loaded>();
    loaded->scene = LoadScene(name, o);
    loaded->tracer = std::make_unique<RayTracer>(loaded->scene);
    if (verbose_) Log("scene %s: %zu triangles", name.c_str(), loaded->scene.triangles.size());
    return (scenes_[name] = std::move(loaded)).get();
  } catch (const Error& e) {
    skipped_[name] = e.what();
    Log("scene %s skipped: %s", name.c_str(), e.what());
    return nullptr;
  }
}

std::string Workspace::SkipReason(const std::string& name) const {
  auto it = skipped_.find(name);
  return it == skipped_.end() ? "" : it->second;
}

fs::path Workspace::CachePath(const std::string& name, uint32_t points, uint32_t vpls) const {
  return cacheDir_ / CacheFileName(name, points, vpls, 1);
}

std::unique_ptr<Precomputed> Workspace::Pre(const std::string& name, uint32_t points,
                                            uint32_t vpls) {
  const Loaded* loaded = Get(name);
  if (!loaded) throw Error("experiments: scene " + name + " is not available");
  PrecomputeOptions po;
  po.points = points;
  po.vpls = vpls;
  po.seed = 1;
  const fs::path path = CachePath(name, points, vpls);
  bool started = false;  // the first progress report means a build
  const ProgressFn progress = [&](std::string_view, double) {
    if (!started && verbose_)
      Log("pre-process %s: %u points, %u VPLs ...", name.c_str(), points, vpls);
    started = true;
  };
  Stopwatch w;
  CachedPrecompute cached =
      LoadOrPrecompute(path.string(), loaded->scene, *loaded->tracer, po, progress);
  if (!cached.stale.empty()) Log("%s; rebuilt", cached.stale.c_str());
  auto pre = std::make_unique<Precomputed>(std::move(cached.pre));
  if (cached.read) {
    ++read_;
    return pre;
  }
  buildCpuSeconds_ += 1e-3 * w.CpuMs();
  ++built_;
  if (verbose_)
    Log("pre-process %s: %zu points, %zu VPLs in %.1f s (%.1f CPU s)", name.c_str(),
        pre->points.size(), pre->vpls.size(), 1e-3 * w.WallMs(), 1e-3 * w.CpuMs());
  return pre;
}

// ---- images ----

float AutoScale(const Image& image) {
  std::vector<float> lum;
  lum.reserve(image.pixels.size());
  for (const Rgb& p : image.pixels) lum.push_back(p.Luminance());
  if (lum.empty()) return 1;
  const size_t k = std::min(lum.size() - 1, lum.size() * 99 / 100);
  std::nth_element(lum.begin(), lum.begin() + static_cast<std::ptrdiff_t>(k), lum.end());
  const float p99 = lum[k];
  return p99 > 0 && std::isfinite(p99) ? 0.8f / p99 : 1.0f;
}

float Display(float linear, float scale) {
  return std::round(255.0f * LinearToSrgb(std::clamp(linear * scale, 0.0f, 1.0f))) / 255.0f;
}

Image DifferenceImage(const Image& a, const Image& b, float scale, float magnification) {
  Image d(a.width, a.height);
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const float v = std::min(1.0f, magnification * std::abs(Display(a.pixels[i][c], scale) -
                                                              Display(b.pixels[i][c], scale)));
      d.pixels[i][c] = SrgbToLinear(v);
    }
  return d;
}

float MaxDisplayDifference(const Image& a, const Image& b, float scale) {
  float m = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c)
      m = std::max(m, std::abs(Display(a.pixels[i][c], scale) - Display(b.pixels[i][c], scale)));
  return m;
}

double MeanDisplayDifference(const Image& a, const Image& b, float scale) {
  double sum = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c)
      sum += std::abs(Display(a.pixels[i][c], scale) - Display(b.pixels[i][c], scale));
  return a.pixels.empty() ? 0 : sum / (3.0 * static_cast<double>(a.pixels.size()));
}

Image Scaled(const Image& image, float scale) {
  Image s = image;
  for (Rgb& p : s.pixels) p *= scale;
  return s;
}

Image Montage(std::span<const Image> images, int gap) {
  if (images.empty()) return {};
  const int h = images[0].height;
  int w = 0;
  for (const Image& im : images) w += im.width;
  w += gap * static_cast<int>(images.size() - 1);
  Image m(w, h);
  int x0 = 0;
  for (const Image& im : images) {
    for (int y = 0; y < std::min(h, im.height); ++y)
      for (int x = 0; x < im.width; ++x) m.At(x0 + x, y) = im.At(x, y);
    x0 += im.width + gap;
  }
  return m;
}

}  // namespace lcgi::app::exp

// `lcgi view <scene>`: an SDL2 window with the live render, indirect light included. Each frame
// in which a light changed runs the run-time stage (VPL update -> tree refresh -> Lightcuts or
// brute force, thesis Figure 3.2(b)) and the renderer draws into a streaming texture. The keys
// are listed in docs/viewer.md and behind H; --script drives it from a file (viewscript.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <tbb/parallel_for.h>

#include "lcgi/app/command.h"
#include "lcgi/app/gioptions.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/app/viewanimation.h"
#include "lcgi/app/viewcamera.h"
#include "lcgi/app/viewframe.h"
#include "lcgi/app/viewscript.h"
#include "lcgi/app/viewvideo.h"
#include "lcgi/render/camera.h"
#include "lcgi/render/pointsetlight.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/error.h"

#ifdef LCGI_HAVE_SDL2
#define SDL_MAIN_HANDLED
#include <SDL.h>
#endif

namespace lcgi::app {
namespace {

struct ViewArgs {
  SceneArgs scene;
  GiArgs gi;              ///< pre-process / cache and the run-time options (always on)
  int width = 1280;       ///< window width, pixels
  int height = 720;       ///< window height, pixels
  float exposure = 0;     ///< display exposure, stops
  std::string script;     ///< --script: scripted events (viewscript.h)
  int frames = 0;         ///< --frames: close after this many frames; 0 = run until closed
  std::string record;     ///< --record: video file piped through ffmpeg
  double recordFps = 30;  ///< --record-fps
  bool fullRes = false;   ///< --full-res: no half resolution while the camera moves
  bool play = false;      ///< --play: start with the light animation running
};

#ifdef LCGI_HAVE_SDL2

const char* const kHelp =
    "mouse drag  turn the camera        W A S D Q E  fly (Shift: faster)   R  reset camera\n"
    "Tab         select the next light  arrows  move it   PgUp PgDn  up / down\n"
    "J L / I K   turn / tilt a spot     C  cycle its colour   + -  intensity\n"
    "1 2 3       direct / indirect / both     N  nearest point / interpolation\n"
    "P           point-set overlay      V  VPL overlay (colour = power)\n"
    "B           bound sphere / box / brute   [ ]  smaller / larger tau\n"
    "Space       play the light animation     F12  screenshot   H  this help   Esc  quit";

/// The colours C cycles through (largest channel 1; the intensity level is kept).
const Rgb kPalette[] = {{1, 1, 1},        {1, 0.8f, 0.55f}, {0.6f, 0.75f, 1},
                        {1, 0.25f, 0.2f}, {0.3f, 1, 0.35f}, {0.3f, 0.45f, 1}};
const float kTaus[] = {0.002f, 0.005f, 0.01f, 0.02f, 0.05f, 0.1f, 0.2f, 0.5f, 1.0f};
const char* const kBounds[] = {"sphere", "box", "brute"};

/// One line, for an error message: SDL's text with line breaks replaced.
std::string SdlError() {
  std::string s = SDL_GetError();
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s.empty() ? "unknown SDL error" : s;
}

/// Initialises SDL video and closes it at the end of the scope.
class SdlVideo {
 public:
  SdlVideo() {
    SDL_SetMainReady();
    if (SDL_Init(SDL_INIT_VIDEO) != 0) {
      const char* display = std::getenv("DISPLAY");
      const char* wayland = std::getenv("WAYLAND_DISPLAY");
      const bool none = (!display || !*display) && (!wayland || !*wayland);
      throw Error(std::string("view: cannot open a window: ") + SdlError() +
                  (none ? " (no display: DISPLAY is not set; run under a desktop or with "
                          "`xvfb-run -a lcgi view ...`)"
                        : ""));
    }
  }
  ~SdlVideo() { SDL_Quit(); }
  SdlVideo(const SdlVideo&) = delete;
  SdlVideo& operator=(const SdlVideo&) = delete;
};

/// The window, its renderer and the streaming texture the frames are copied into.
class Window {
 public:
  Window(const std::string& title, int width, int height, bool resizable) {
    window_ = SDL_CreateWindow(title.c_str(), SDL_WINDOWPOS_CENTERED, SDL_WINDOWPOS_CENTERED, width,
                               height, SDL_WINDOW_SHOWN | (resizable ? SDL_WINDOW_RESIZABLE : 0));
    if (!window_) throw Error("view: cannot open a window: " + SdlError());
    renderer_ = SDL_CreateRenderer(window_, -1, 0);
    if (!renderer_) renderer_ = SDL_CreateRenderer(window_, -1, SDL_RENDERER_SOFTWARE);
    if (!renderer_) throw Error("view: cannot create an SDL renderer: " + SdlError());
    Resize(width, height);
  }
  ~Window() {
    if (texture_) SDL_DestroyTexture(texture_);
    if (renderer_) SDL_DestroyRenderer(renderer_);
    if (window_) SDL_DestroyWindow(window_);
  }
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  void Resize(int width, int height) {
    if (texture_) SDL_DestroyTexture(texture_);
    texture_ = SDL_CreateTexture(renderer_, SDL_PIXELFORMAT_RGB24, SDL_TEXTUREACCESS_STREAMING,
                                 width, height);
    if (!texture_) throw Error("view: cannot create a texture: " + SdlError());
    width_ = width, height_ = height;
  }

  /// Copies the frame into the texture and shows it.
  void Present(const Frame8& frame) {
    void* pixels = nullptr;
    int pitch = 0;
    if (SDL_LockTexture(texture_, nullptr, &pixels, &pitch) == 0) {
      const size_t row = static_cast<size_t>(frame.width) * 3;
      for (int y = 0; y < std::min(frame.height, height_); ++y)
        std::memcpy(static_cast<uint8_t*>(pixels) + static_cast<size_t>(y) * pitch,
                    &frame.rgb[y * row], std::min(row, static_cast<size_t>(width_) * 3));
      SDL_UnlockTexture(texture_);
    }
    SDL_RenderClear(renderer_);
    SDL_RenderCopy(renderer_, texture_, nullptr, nullptr);
    SDL_RenderPresent(renderer_);
  }

  void SetTitle(const std::string& title) { SDL_SetWindowTitle(window_, title.c_str()); }
  [[nodiscard]] uint32_t id() const { return SDL_GetWindowID(window_); }

 private:
  SDL_Window* window_ = nullptr;
  SDL_Renderer* renderer_ = nullptr;
  SDL_Texture* texture_ = nullptr;
  int width_ = 0, height_ = 0;
};

/// Indirect light with the options the keys change: the bound (B), tau ([ ]) and the lookup
/// (N). Uses the session's own pipeline while the options are those of the command line, and a
/// pipeline of its own over the same pre-process otherwise.
class LiveGi {
 public:
  LiveGi(const RayTracer& tracer, const GiArgs& args)
      : tracer_(tracer), args_(args), session_(tracer.scene(), tracer, args) {
    bound_ = args.bound;
    tau_ = args.gi.cuts.tau;
    lookup_ = args.nearest ? Lookup::kNearest : Lookup::kInterpolate;
  }

  void Update(std::span<const Light> lights) {
    if (UsesSession())
      session_.Update(lights, &stats_);
    else
      own_->Update(lights, &stats_);
    if (light_) {
      light_->SetIrradiance(Active().irradiance());
    } else {
      light_ = std::make_unique<PointSetLight>(session_.pointSet(), Active().irradiance(), lookup_);
    }
  }

  /// The next bound of sphere -> box -> brute -> sphere.
  void CycleBound() {
    int i = 0;
    while (i < 3 && bound_ != kBounds[i]) ++i;
    bound_ = kBounds[(i + 1) % 3];
    Rebuild();
  }
  /// The next smaller (step -1) or larger (+1) tau of the list.
  void StepTau(int step) {
    const int n = static_cast<int>(std::size(kTaus));
    float next = step < 0 ? kTaus[0] : kTaus[n - 1];
    for (int i = 0; i < n; ++i) {
      if (step < 0 && kTaus[i] < tau_ * 0.999f) next = kTaus[i];  // largest smaller entry
      if (step > 0 && kTaus[i] > tau_ * 1.001f) {
        next = kTaus[i];  // smallest larger entry
        break;
      }
    }
    tau_ = next;
    Rebuild();
  }
  void ToggleLookup() {
    lookup_ = lookup_ == Lookup::kNearest ? Lookup::kInterpolate : Lookup::kNearest;
    if (light_)
      light_ = std::make_unique<PointSetLight>(session_.pointSet(), Active().irradiance(), lookup_);
  }

  [[nodiscard]] const IndirectLight* indirect() const { return light_.get(); }
  [[nodiscard]] const GiFrameStats& stats() const { return stats_; }
  [[nodiscard]] GiPipeline& Active() { return UsesSession() ? session_.pipeline() : *own_; }
  [[nodiscard]] const GiSession& session() const { return session_; }
  [[nodiscard]] const std::string& bound() const { return bound_; }
  [[nodiscard]] float tau() const { return tau_; }
  [[nodiscard]] Lookup lookup() const { return lookup_; }

 private:
  [[nodiscard]] bool UsesSession() const {
    return !own_ && bound_ == args_.bound && tau_ == args_.gi.cuts.tau;
  }
  void Rebuild() {
    light_.reset();  // it reads the pipeline's irradiance: invalid until the next Update
    own_.reset();
    if (bound_ == args_.bound && tau_ == args_.gi.cuts.tau) return;
    GiArgs args = args_;  // the command line's options with this bound and tau
    args.bound = bound_;
    args.gi.cuts.tau = tau_;
    own_ = std::make_unique<GiPipeline>(tracer_, session_.precomputed(),
                                        ResolveGiOptions(args, session_.precomputed()));
  }

  const RayTracer& tracer_;
  const GiArgs& args_;
  GiSession session_;
  std::unique_ptr<GiPipeline> own_;
  std::string bound_;
  float tau_ = 0.02f;
  Lookup lookup_ = Lookup::kInterpolate;
  GiFrameStats stats_;
  std::unique_ptr<PointSetLight> light_;
};

/// Which of the positions seen from the camera are not hidden: one occlusion ray each, from the
/// camera to the point lifted off its surface towards the camera. Points whose surface faces away
/// are hidden.
std::vector<uint8_t> VisibleFrom(const RayTracer& tracer, Vec3 eye, std::span<const Vec3> position,
                                 std::span<const Vec3> normal, float lift) {
  std::vector<uint8_t> visible(position.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, position.size(), 1024),
                    [&](const tbb::blocked_range<size_t>& r) {
                      std::vector<Ray> rays;
                      std::vector<size_t> index;
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        const Vec3 toEye = eye - position[i];
                        if (Dot(toEye, normal[i]) <= 0) continue;
                        Ray ray;
                        ray.org = eye;
                        ray.dir = position[i] + normal[i] * lift - eye;
                        ray.tfar = 1;
                        rays.push_back(ray);
                        index.push_back(i);
                      }
                      tracer.OccludedStream(rays);
                      for (size_t k = 0; k < rays.size(); ++k)
                        visible[index[k]] = rays[k].tfar >= 0 ? 1 : 0;
                    });
  return visible;
}

/// The viewer: state, event handling and the frame loop.
class Viewer {
 public:
  Viewer(const ViewArgs& args, const Scene& scene, const RayTracer& tracer, Window& window,
         std::vector<ScriptEvent> script)
      : args_(args),
        scene_(scene),
        tracer_(tracer),
        renderer_(tracer),
        window_(window),
        script_(std::move(script)),
        camera_(scene.camera),
        lights_(scene.lights),
        width_(args.width),
        height_(args.height) {
    const Bounds3 b = scene.Bounds();
    diagonal_ = std::max(1e-3f, b.Diagonal());
    lift_ = std::max(1e-5f, 1e-4f * diagonal_) * 10;
    if (HasOwnAnimation(scene)) {
      // Start on the animation's path at --light-time (else 0) only when playing; the scene's
      // pose otherwise (which is that point of the path when --light-time is given).
      animTime_ = PathStart(args.scene);
      if (args.play) ApplyAnimation();
    }
    playing_ = args.play;
    window_.SetTitle("lcgi view: " + scene.name + " (pre-processing...)");
    gi_ = std::make_unique<LiveGi>(tracer, args.gi);
    std::printf("view: %s, %zu points, %zu VPLs (%s); press H for the keys\n", scene.name.c_str(),
                gi_->session().precomputed().points.size(),
                gi_->session().precomputed().vpls.size(), gi_->session().origin().c_str());
    std::fflush(stdout);
    if (!args.record.empty())
      video_ = std::make_unique<VideoPipe>(args.record, width_, height_, args.recordFps);
  }

  int Run() {
    const auto start = Clock::now();
    auto last = start;
    while (!quit_) {
      const auto frameStart = Clock::now();
      RunScript(frameStart);
      SDL_Event e;
      bool any = false;
      while (SDL_PollEvent(&e)) any = true, Handle(e);
      if (quit_) break;
      const double dt = scripted() ? 1.0 / 30 : std::clamp(Seconds(frameStart - last), 0.0, 0.1);
      last = frameStart;
      const bool camMoved = MoveCamera(static_cast<float>(dt));
      MoveLight(static_cast<float>(dt));
      if (playing_) {
        animTime_ += static_cast<float>(dt);
        ApplyAnimation();
      }
      pressed_.clear();

      // The run-time stage, when the light changed and indirect light is shown.
      const bool showIndirect = terms_ != LightingTerms::kDirectOnly;
      if (lightsDirty_) giDirty_ = true, renderDirty_ = true, lightsDirty_ = false;
      if (giDirty_ && showIndirect) {
        gi_->Update(lights_);
        giDirty_ = false;
        renderDirty_ = true;
      }
      // Half resolution while the camera moves (pixels doubled), full once it stops.
      const bool half = camMoved && !args_.fullRes && screenshot_.empty();
      if (camMoved) renderDirty_ = true, overlayDirty_ = true;
      if (!half && renderedHalf_) renderDirty_ = true;
      bool rendered = false;
      if (renderDirty_) {
        RenderFrame(half);
        rendered = true;
      }
      if (rendered || composeDirty_) Compose();
      if (!screenshot_.empty()) {
        WritePng(screenshot_, frame_);
        std::printf("view: screenshot %s\n", screenshot_.c_str());
        std::fflush(stdout);
        screenshot_.clear();
      }
      if (video_) Record(frameStart - start);
      display_ = frame_;
      DrawHud();
      if (!capture_.empty()) {
        WritePng(capture_, display_);
        std::printf("view: window capture %s\n", capture_.c_str());
        std::fflush(stdout);
        capture_.clear();
      }
      window_.Present(display_);
      if (rendered) {
        const double ms = Seconds(Clock::now() - frameStart) * 1e3;
        frameMs_ = frameMs_ <= 0 ? ms : 0.8 * frameMs_ + 0.2 * ms;
      }
      UpdateTitle();
      ++frameCount_;
      if (args_.frames > 0 && frameCount_ >= args_.frames) break;
      // Nothing to do: wait for input instead of spinning (never in scripted or counted runs).
      if (!rendered && !any && !scripted() && args_.frames == 0 && !video_ && !playing_ &&
          held_.empty() && !dragging_)
        SDL_WaitEventTimeout(nullptr, 50);
    }
    if (video_) {
      video_->Finish();
      std::printf("view: recorded %ld frames into %s\n", video_->frames(), args_.record.c_str());
    }
    return 0;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

  [[nodiscard]] bool scripted() const { return !script_.empty(); }
  [[nodiscard]] bool Held(SDL_Keycode k) const { return held_.count(k) || pressed_.count(k); }

  // --- script ------------------------------------------------------------------------------

  void PushKey(SDL_Keycode key, bool down) {
    SDL_Event e{};
    e.type = down ? SDL_KEYDOWN : SDL_KEYUP;
    e.key.windowID = window_.id();
    e.key.state = down ? SDL_PRESSED : SDL_RELEASED;
    e.key.keysym.sym = key;
    e.key.keysym.scancode = SDL_GetScancodeFromKey(key);
    SDL_PushEvent(&e);
  }

  /// Issues the script's events due in this frame: up to a wait, a sleep or a screenshot.
  void RunScript(Clock::time_point now) {
    for (auto it = releases_.begin(); it != releases_.end();)
      if (it->first <= frameCount_) {
        PushKey(it->second, false);
        it = releases_.erase(it);
      } else {
        ++it;
      }
    using K = ScriptEvent::Kind;
    while (next_ < script_.size() && frameCount_ >= waitUntil_ && now >= sleepUntil_) {
      const ScriptEvent& e = script_[next_++];
      switch (e.kind) {
        case K::kKey:
          PushKey(e.key, true);
          PushKey(e.key, false);
          break;
        case K::kDown:
          PushKey(e.key, true);
          break;
        case K::kUp:
          PushKey(e.key, false);
          break;
        case K::kHold:
          PushKey(e.key, true);
          releases_.emplace_back(frameCount_ + e.frames, e.key);
          break;
        case K::kDrag: {
          SDL_Event m{};
          m.type = SDL_MOUSEMOTION;
          m.motion.windowID = window_.id();
          m.motion.state = SDL_BUTTON_LMASK;
          m.motion.xrel = static_cast<int>(std::lround(e.dx));
          m.motion.yrel = static_cast<int>(std::lround(e.dy));
          SDL_PushEvent(&m);
          break;
        }
        case K::kWait:
          waitUntil_ = frameCount_ + e.frames;
          return;
        case K::kSleep:
          sleepUntil_ = now + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(e.seconds));
          return;
        case K::kScreenshot:
          screenshot_ = e.file;
          return;
        case K::kCapture:
          capture_ = e.file;
          return;
        case K::kQuit: {
          SDL_Event q{};
          q.type = SDL_QUIT;
          SDL_PushEvent(&q);
          return;
        }
      }
    }
  }

  // --- input -------------------------------------------------------------------------------

  void Handle(const SDL_Event& e) {
    switch (e.type) {
      case SDL_QUIT:
        quit_ = true;
        break;
      case SDL_WINDOWEVENT:
        if (e.window.event == SDL_WINDOWEVENT_SIZE_CHANGED && !video_ &&
            (e.window.data1 != width_ || e.window.data2 != height_) && e.window.data1 > 0 &&
            e.window.data2 > 0) {
          width_ = e.window.data1, height_ = e.window.data2;
          window_.Resize(width_, height_);
          renderDirty_ = overlayDirty_ = true;
        } else if (e.window.event == SDL_WINDOWEVENT_EXPOSED) {
          composeDirty_ = true;
        }
        break;
      case SDL_MOUSEBUTTONDOWN:
        if (e.button.button == SDL_BUTTON_LEFT) dragging_ = true;
        break;
      case SDL_MOUSEBUTTONUP:
        if (e.button.button == SDL_BUTTON_LEFT) dragging_ = false;
        break;
      case SDL_MOUSEMOTION:
        if (e.motion.state & SDL_BUTTON_LMASK) {
          turnX_ += static_cast<float>(e.motion.xrel);
          turnY_ += static_cast<float>(e.motion.yrel);
        }
        break;
      case SDL_KEYDOWN:
        if (!e.key.repeat) {
          held_.insert(e.key.keysym.sym);
          pressed_.insert(e.key.keysym.sym);
          Key(e.key.keysym.sym);
        }
        break;
      case SDL_KEYUP:
        held_.erase(e.key.keysym.sym);
        break;
      default:
        break;
    }
  }

  /// The keys that act once per press.
  void Key(SDL_Keycode k) {
    Light* light = lights_.empty() ? nullptr : &lights_[selected_];
    switch (k) {
      case SDLK_ESCAPE:
        quit_ = true;
        break;
      case SDLK_TAB:
        if (!lights_.empty()) selected_ = (selected_ + 1) % static_cast<int>(lights_.size());
        composeDirty_ = true;
        break;
      case SDLK_c:
        if (light) {
          const float level = light->intensity.Max();
          colour_ = (colour_ + 1) % static_cast<int>(std::size(kPalette));
          light->intensity = kPalette[colour_] * (level > 0 ? level : 1.0f);
          lightsDirty_ = true;
        }
        break;
      case SDLK_EQUALS:
      case SDLK_PLUS:
      case SDLK_KP_PLUS:
        // Up to kMaxIntensity, beyond which ValidateLights refuses the light (held down, the
        // key reaches it in some ten seconds).
        if (light &&
            std::max({light->intensity.r, light->intensity.g, light->intensity.b}) * 1.25f <=
                kMaxIntensity)
          light->intensity = light->intensity * 1.25f, lightsDirty_ = true;
        break;
      case SDLK_MINUS:
      case SDLK_KP_MINUS:
        if (light) light->intensity = light->intensity * 0.8f, lightsDirty_ = true;
        break;
      case SDLK_1:
        SetTerms(LightingTerms::kDirectOnly);
        break;
      case SDLK_2:
        SetTerms(LightingTerms::kIndirectOnly);
        break;
      case SDLK_3:
        SetTerms(LightingTerms::kAll);
        break;
      case SDLK_n:
        gi_->ToggleLookup();
        renderDirty_ = true;
        break;
      case SDLK_p:
        showPoints_ = !showPoints_;
        composeDirty_ = overlayDirty_ = true;
        break;
      case SDLK_v:
        showVpls_ = !showVpls_;
        composeDirty_ = overlayDirty_ = true;
        break;
      case SDLK_b:
        gi_->CycleBound();
        giDirty_ = overlayDirty_ = true;  // the VPLs come in another order
        break;
      case SDLK_LEFTBRACKET:
        gi_->StepTau(-1);
        giDirty_ = true;
        break;
      case SDLK_RIGHTBRACKET:
        gi_->StepTau(+1);
        giDirty_ = true;
        break;
      case SDLK_SPACE:
        playing_ = !playing_;
        break;
      case SDLK_h:
        help_ = !help_;
        composeDirty_ = true;
        break;
      case SDLK_r:
        camera_ = FlyCamera(scene_.camera);
        renderDirty_ = overlayDirty_ = true;
        break;
      case SDLK_F12: {
        char name[64];
        const std::time_t t = std::time(nullptr);
        std::strftime(name, sizeof(name), "lcgi-view-%Y%m%d-%H%M%S", std::localtime(&t));
        screenshot_ = std::string(name) + "-" + std::to_string(frameCount_) + ".png";
        break;
      }
      default:
        break;
    }
  }

  void SetTerms(LightingTerms t) {
    if (terms_ == t) return;
    terms_ = t;
    renderDirty_ = true;
  }

  /// Applies mouse turns and held fly keys; true when the camera changed.
  bool MoveCamera(float dt) {
    bool moved = false;
    if (turnX_ != 0 || turnY_ != 0) {
      camera_.Turn(-turnX_ * 0.004f, -turnY_ * 0.004f);
      turnX_ = turnY_ = 0;
      moved = true;
    }
    Vec3 d{0, 0, 0};
    if (Held(SDLK_w)) d.z += 1;
    if (Held(SDLK_s)) d.z -= 1;
    if (Held(SDLK_d)) d.x += 1;
    if (Held(SDLK_a)) d.x -= 1;
    if (Held(SDLK_e)) d.y += 1;
    if (Held(SDLK_q)) d.y -= 1;
    if (LengthSquared(d) > 0) {
      const float fast = Held(SDLK_LSHIFT) || Held(SDLK_RSHIFT) ? 4.0f : 1.0f;
      camera_.Move(d * (0.3f * diagonal_ * fast * dt));
      moved = true;
    }
    return moved;
  }

  /// Applies the held light keys to the selected light.
  void MoveLight(float dt) {
    if (lights_.empty()) return;
    Light& l = lights_[selected_];
    const Vec3 up = camera_.Up();
    Vec3 ahead = camera_.Forward() - up * Dot(camera_.Forward(), up);
    ahead = LengthSquared(ahead) > 1e-12f ? Normalize(ahead) : camera_.Right();
    const Vec3 right = camera_.Right();
    Vec3 d{0, 0, 0};
    if (Held(SDLK_UP)) d += ahead;
    if (Held(SDLK_DOWN)) d -= ahead;
    if (Held(SDLK_RIGHT)) d += right;
    if (Held(SDLK_LEFT)) d -= right;
    if (Held(SDLK_PAGEUP)) d += up;
    if (Held(SDLK_PAGEDOWN)) d -= up;
    if (LengthSquared(d) > 0) {
      l.position += d * (0.2f * diagonal_ * dt);
      lightsDirty_ = true;
    }
    const float turn = 1.0f * dt;  // radians per second
    float yaw = 0, tilt = 0;
    if (Held(SDLK_j)) yaw += turn;
    if (Held(SDLK_l)) yaw -= turn;
    if (Held(SDLK_i)) tilt += turn;
    if (Held(SDLK_k)) tilt -= turn;
    if ((yaw != 0 || tilt != 0) && l.type == LightType::kSpot) {
      Vec3 dir = RotateAbout(l.direction, up, yaw);
      const Vec3 side = Cross(dir, up);
      if (LengthSquared(side) > 1e-12f) dir = RotateAbout(dir, Normalize(side), tilt);
      l.direction = Normalize(dir);
      lightsDirty_ = true;
    }
  }

  /// The animated light on its path at animTime_ (position and direction; colour and intensity
  /// stay as set with C and +/-).
  void ApplyAnimation() {
    const std::vector<Light> pose = MovingLights(scene_, animTime_);
    const int a = HasOwnAnimation(scene_) ? scene_.animation.light : 0;
    if (a >= static_cast<int>(lights_.size())) return;
    lights_[a].position = pose[a].position;
    lights_[a].direction = pose[a].direction;
    lightsDirty_ = true;
  }

  // --- frames ------------------------------------------------------------------------------

  void RenderFrame(bool half) {
    RenderOptions o;
    o.width = half ? std::max(1, width_ / 2) : width_;
    o.height = half ? std::max(1, height_ / 2) : height_;
    o.terms = terms_;
    const IndirectLight* indirect =
        terms_ == LightingTerms::kDirectOnly ? nullptr : gi_->indirect();
    RenderStats s;
    renderer_.RenderInto(image_, camera_.ToCamera(), lights_, o, indirect, &s, &primaryHits_);
    renderMs_ = s.totalSeconds * 1e3;
    renderedHalf_ = half;
    renderDirty_ = false;
    composeDirty_ = true;
  }

  /// The picture: the render tone mapped, with the point or VPL overlay.
  void Compose() {
    ToneMap(image_, args_.exposure, width_, height_, frame_);
    composeDirty_ = false;
    if (!showPoints_ && !showVpls_) return;
    const Camera cam = camera_.ToCamera();
    const PinholeCamera pc = PinholeCamera::From(cam, width_, height_);
    const Precomputed& pre = gi_->session().precomputed();
    if (overlayDirty_ || vplsOf_ != &gi_->Active()) {
      overlayDirty_ = false;
      std::vector<Vec3> p, n;
      for (const SurfacePoint& s : pre.points) p.push_back(s.position), n.push_back(s.normal);
      pointVisible_ = VisibleFrom(tracer_, cam.position, p, n, lift_);
      p.clear(), n.clear();
      for (const Vpl& v : gi_->Active().vpls()) p.push_back(v.position), n.push_back(v.normal);
      vplVisible_ = VisibleFrom(tracer_, cam.position, p, n, lift_);
      vplsOf_ = &gi_->Active();
    }
    const float scale = std::exp2(args_.exposure);
    if (showPoints_) {
      const std::vector<Rgb>& e = gi_->Active().irradiance();
      for (size_t j = 0; j < pre.points.size() && j < pointVisible_.size(); ++j) {
        float x, y;
        if (!pointVisible_[j] || !ProjectToPixel(pc, pre.points[j].position, width_, height_, x, y))
          continue;
        // The stored irradiance as the radiance of a white Lambertian surface, E / pi.
        const Rgb c = j < e.size() ? e[j] * (1 / kPi) : Rgb{};
        DrawDot(frame_, static_cast<int>(x), static_cast<int>(y), 1, Rgb8{0, 0, 0});
        frame_.Set(static_cast<int>(x), static_cast<int>(y),
                   Rgb8{EncodeSrgb8(c.r, scale), EncodeSrgb8(c.g, scale), EncodeSrgb8(c.b, scale)});
      }
    }
    if (showVpls_) {
      const GiPipeline& g = gi_->Active();
      const std::span<const Vpl> vpls = g.vpls();
      const std::vector<Rgb>& power = g.vplPower();
      float top = 0;
      for (const Rgb& w : power) top = std::max(top, w.Luminance());
      for (size_t i = 0; i < vpls.size() && i < vplVisible_.size(); ++i) {
        float x, y;
        if (!vplVisible_[i] || !ProjectToPixel(pc, vpls[i].position, width_, height_, x, y))
          continue;
        // Power on a log scale over three decades below the brightest VPL.
        const float w = i < power.size() ? power[i].Luminance() : 0;
        const float t = top > 0 && w > 0 ? 1 + std::log10(w / top) / 3 : 0;
        DrawDot(frame_, static_cast<int>(x), static_cast<int>(y), 2, HeatColour(t));
      }
    }
  }

  void Record(Clock::duration elapsed) {
    if (scripted()) {
      video_->Write(frame_);  // one video frame per viewer frame: reproducible
      return;
    }
    // Real time: repeat the frame until the video has caught up with the clock.
    const long due = static_cast<long>(Seconds(elapsed) * args_.recordFps) + 1;
    do video_->Write(frame_);
    while (video_->frames() < due);
  }

  // The frame's method: "brute", "sphere", "box"; with --bound auto the one it took.
  [[nodiscard]] std::string Method(const GiFrameStats& s) const {
    const std::string used = FrameMethod(gi_->bound(), s.bruteForce);
    return gi_->bound() == "auto" ? "auto: " + used : used;
  }

  [[nodiscard]] std::string StatusLine() const {
    const GiFrameStats& s = gi_->stats();
    const char* terms = terms_ == LightingTerms::kDirectOnly     ? "direct"
                        : terms_ == LightingTerms::kIndirectOnly ? "indirect"
                                                                 : "direct+indirect";
    char line[512];
    std::snprintf(line, sizeof(line),
                  "%.1f fps | vpl %.1f tree %.1f cuts %.1f render %.1f ms | cut %.1f | %s tau "
                  "%g | %s %s | light %d/%zu%s%s",
                  frameMs_ > 0 ? 1e3 / frameMs_ : 0.0, s.vplMs, s.treeMs, s.cutsMs, renderMs_,
                  s.meanCut, Method(s).c_str(), gi_->tau(), terms,
                  gi_->lookup() == Lookup::kNearest ? "nearest" : "interp", selected_ + 1,
                  lights_.size(), playing_ ? " | playing" : "", renderedHalf_ ? " | half" : "");
    return line;
  }

  void DrawHud() {
    const std::string line = StatusLine();
    const auto [w, h] = TextSize(line);
    FillRect(display_, 0, 0, std::min(display_.width, w + 8), h + 4, Rgb8{0, 0, 0}, 0.6f);
    DrawText(display_, 4, 2, line, Rgb8{255, 255, 255});
    // The selected light, when in view: a yellow ring.
    if (!lights_.empty()) {
      const PinholeCamera pc = PinholeCamera::From(camera_.ToCamera(), width_, height_);
      float x, y;
      if (ProjectToPixel(pc, lights_[selected_].position, width_, height_, x, y))
        for (int a = 0; a < 24; ++a) {
          const float t = a * (2 * kPi / 24);
          display_.Set(static_cast<int>(x + 5 * std::cos(t)), static_cast<int>(y + 5 * std::sin(t)),
                       Rgb8{255, 220, 0});
        }
    }
    if (help_) {
      const auto [hw, hh] = TextSize(kHelp);
      const int x = std::max(0, (display_.width - hw) / 2),
                y = std::max(h + 8, (display_.height - hh) / 2);
      FillRect(display_, x - 6, y - 6, hw + 12, hh + 12, Rgb8{0, 0, 0}, 0.75f);
      DrawText(display_, x, y, kHelp, Rgb8{255, 255, 200});
    }
  }

  void UpdateTitle() {
    const auto now = Clock::now();
    if (now - titleTime_ < std::chrono::milliseconds(250)) return;
    titleTime_ = now;
    window_.SetTitle("lcgi view: " + scene_.name + " | " + StatusLine());
  }

  const ViewArgs& args_;
  const Scene& scene_;
  const RayTracer& tracer_;
  Renderer renderer_;
  PrimaryHits primaryHits_;  // the camera rays' hits while only the lights change
  Window& window_;
  std::vector<ScriptEvent> script_;
  size_t next_ = 0;
  long waitUntil_ = 0;
  Clock::time_point sleepUntil_{};
  std::vector<std::pair<long, SDL_Keycode>> releases_;
  std::string screenshot_, capture_;

  std::unique_ptr<LiveGi> gi_;
  std::unique_ptr<VideoPipe> video_;
  FlyCamera camera_;
  std::vector<Light> lights_;
  int selected_ = 0, colour_ = 0;
  float animTime_ = 0;
  bool playing_ = false;
  float diagonal_ = 1, lift_ = 1e-3f;
  int width_, height_;
  LightingTerms terms_ = LightingTerms::kAll;
  bool showPoints_ = false, showVpls_ = false, help_ = false;

  std::set<SDL_Keycode> held_, pressed_;
  bool dragging_ = false;
  float turnX_ = 0, turnY_ = 0;
  bool quit_ = false;
  bool lightsDirty_ = true, giDirty_ = true, renderDirty_ = true, composeDirty_ = true;
  bool overlayDirty_ = true, renderedHalf_ = false;
  std::vector<uint8_t> pointVisible_, vplVisible_;
  const GiPipeline* vplsOf_ = nullptr;

  Image image_;
  Frame8 frame_, display_;
  double renderMs_ = 0, frameMs_ = 0;
  long frameCount_ = 0;
  Clock::time_point titleTime_{};
};

int Run(const ViewArgs& a) {
  if (a.width < 16 || a.height < 16 || a.width > 8192 || a.height > 8192)
    throw Error("--width/--height: the window must be 16..8192 pixels each way");
  if (!std::isfinite(a.exposure) || std::abs(a.exposure) > 64)
    throw Error("--exposure: must be in [-64, 64] stops");
  if (!(a.recordFps > 0 && a.recordFps <= 240)) throw Error("--record-fps: must be in (0, 240]");
  std::vector<ScriptEvent> script;
  if (!a.script.empty())
    script = ReadScript(a.script, [](std::string_view name) {
      const SDL_Keycode k = SDL_GetKeyFromName(std::string(name).c_str());
      return k == SDLK_UNKNOWN ? -1 : static_cast<int>(k);
    });
  if (!a.record.empty()) CheckVideoPath(a.record);
  const Scene scene = LoadSceneFromArgs(a.scene);
  SdlVideo video;  // fails here, before the pre-process, when there is no display
  Window window("lcgi view: " + scene.name, a.width, a.height, a.record.empty());
  const RayTracer tracer(scene);
  Viewer viewer(a, scene, tracer, window, std::move(script));
  return viewer.Run();
}

#else  // no SDL2

int Run(const ViewArgs&) {
  throw Error("view: this lcgi was built without SDL2 (install libsdl2-dev and rebuild)");
}

#endif

void AddOptions(CLI::App& app, ViewArgs& a) {
  AddSceneOptions(app, a.scene);
  AddGiOptions(app, a.gi, /*withSwitch=*/false);
  a.gi.gi.temporalCuts = true;
  AddTemporalCutsOption(app, a.gi.gi.temporalCuts);
  app.add_option("--width", a.width, "window width, pixels")->capture_default_str();
  app.add_option("--height", a.height, "window height, pixels")->capture_default_str();
  app.add_option("--exposure", a.exposure, "display exposure, stops")->capture_default_str();
  app.add_option("--script", a.script,
                 "events from a file, one a line: key K, down K, up K, hold K N, drag DX DY, "
                 "wait N, sleep S, screenshot F, capture F, quit");
  app.add_option("--frames", a.frames, "close after N frames (0: when the window is closed)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000000));
  app.add_option("--record", a.record, "pipe the frames to ffmpeg into this video (.mp4)");
  app.add_option("--record-fps", a.recordFps, "frame rate of --record")->capture_default_str();
  app.add_flag("--full-res", a.fullRes, "keep the full resolution while the camera moves");
  app.add_flag("--play", a.play, "start with the light animation playing (Space toggles)");
}

const Registrar kRegistrar{{"view", "interactive window with live indirect light (SDL2)",
                            [](CLI::App& app) -> std::function<int()> {
                              auto args = std::make_shared<ViewArgs>();
                              AddOptions(app, *args);
                              return [args] { return Run(*args); };
                            }}};

}  // namespace
}  // namespace lcgi::app

#pragma once
// An off-screen frame: RGBA8 colour and 32-bit float depth (the renderer uses
// reversed Z). Rendering always goes here; windows get a blit, files a read-back.
// With samples > 1 drawing goes to a multisampled framebuffer (antialiased
// triangle edges: at one sample per pixel a dense model aliases by itself), which
// resolves into the single-sampled one before anything reads it.

#include <fv/image/Image.h>

#include <epoxy/gl.h>

#include <vector>

namespace fv {

class RenderTarget {
 public:
  RenderTarget(int width, int height, int samples = 1);
  ~RenderTarget();
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  void resize(int width, int height);
  int width() const { return mWidth; }
  int height() const { return mHeight; }
  int samples() const { return mSamples; }
  // Binds the framebuffer drawing goes to (the multisampled one, if any).
  void bind() const;
  // Resolves multisampled drawing into the single-sampled images (once per change).
  void resolve() const;
  // The colour (top row first) with alpha set where something was drawn.
  Image readColor() const;
  // The depth, bottom row first (GL's order), into `out` (resized): waits for the
  // drawing. Single-sampled targets only (false otherwise: a resolved multisampled
  // depth keeps one sample, not the farthest).
  bool readDepth(std::vector<float>& out) const;
  // Copies the colour into the default framebuffer of a window of that size.
  void blitToWindow(int windowWidth, int windowHeight) const;

 private:
  void create();
  void destroy();
  int mWidth, mHeight, mSamples;
  GLuint mFbo = 0, mColor = 0, mDepth = 0;
  GLuint mMsFbo = 0, mMsColor = 0, mMsDepth = 0;
  mutable bool mDirty = false;
};

}  // namespace fv

#pragma once
// An off-screen frame: RGBA8 colour and 32-bit float depth (the renderer uses
// reversed Z). Rendering always goes here; windows get a blit, files a read-back.

#include <fv/image/Image.h>

#include <epoxy/gl.h>

namespace fv {

class RenderTarget {
 public:
  RenderTarget(int width, int height);
  ~RenderTarget();
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  void resize(int width, int height);
  int width() const { return mWidth; }
  int height() const { return mHeight; }
  GLuint framebuffer() const { return mFbo; }
  GLuint depthTexture() const { return mDepth; }
  void bind() const;
  // The colour (top row first) with alpha set where something was drawn.
  Image readColor() const;
  // Copies the colour into the default framebuffer of a window of that size.
  void blitToWindow(int windowWidth, int windowHeight) const;

 private:
  void create();
  void destroy();
  int mWidth, mHeight;
  GLuint mFbo = 0, mColor = 0, mDepth = 0;
};

}  // namespace fv

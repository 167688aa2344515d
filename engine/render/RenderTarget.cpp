#include <fv/render/RenderTarget.h>

#include <fv/core/Error.h>

#include <vector>

namespace fv {

RenderTarget::RenderTarget(int width, int height, int samples) : mWidth(width), mHeight(height), mSamples(samples) {
  GLint most = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &most);
  if (mSamples < 1 || mSamples > most)
    throw Error(std::to_string(mSamples) + " samples per pixel: this GL offers 1 to " + std::to_string(most));
  create();
}

RenderTarget::~RenderTarget() { destroy(); }

void RenderTarget::create() {
  glCreateTextures(GL_TEXTURE_2D, 1, &mColor);
  glTextureStorage2D(mColor, 1, GL_RGBA8, mWidth, mHeight);
  glCreateTextures(GL_TEXTURE_2D, 1, &mDepth);
  glTextureStorage2D(mDepth, 1, GL_DEPTH_COMPONENT32F, mWidth, mHeight);
  glTextureParameteri(mDepth, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(mDepth, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glCreateFramebuffers(1, &mFbo);
  glNamedFramebufferTexture(mFbo, GL_COLOR_ATTACHMENT0, mColor, 0);
  glNamedFramebufferTexture(mFbo, GL_DEPTH_ATTACHMENT, mDepth, 0);
  if (glCheckNamedFramebufferStatus(mFbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw Error("cannot create a " + std::to_string(mWidth) + "x" + std::to_string(mHeight) + " framebuffer");
  if (mSamples > 1) {
    glCreateRenderbuffers(1, &mMsColor);
    glNamedRenderbufferStorageMultisample(mMsColor, mSamples, GL_RGBA8, mWidth, mHeight);
    glCreateRenderbuffers(1, &mMsDepth);
    glNamedRenderbufferStorageMultisample(mMsDepth, mSamples, GL_DEPTH_COMPONENT32F, mWidth, mHeight);
    glCreateFramebuffers(1, &mMsFbo);
    glNamedFramebufferRenderbuffer(mMsFbo, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, mMsColor);
    glNamedFramebufferRenderbuffer(mMsFbo, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, mMsDepth);
    if (glCheckNamedFramebufferStatus(mMsFbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("cannot create a " + std::to_string(mWidth) + "x" + std::to_string(mHeight) + " framebuffer with " +
                  std::to_string(mSamples) + " samples");
  }
}

void RenderTarget::destroy() {
  if (mFbo) glDeleteFramebuffers(1, &mFbo);
  if (mColor) glDeleteTextures(1, &mColor);
  if (mDepth) glDeleteTextures(1, &mDepth);
  if (mMsFbo) glDeleteFramebuffers(1, &mMsFbo);
  if (mMsColor) glDeleteRenderbuffers(1, &mMsColor);
  if (mMsDepth) glDeleteRenderbuffers(1, &mMsDepth);
  mFbo = mColor = mDepth = mMsFbo = mMsColor = mMsDepth = 0;
}

void RenderTarget::resize(int width, int height) {
  if (width == mWidth && height == mHeight) return;
  destroy();
  mWidth = width;
  mHeight = height;
  create();
}

void RenderTarget::bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, mMsFbo ? mMsFbo : mFbo);
  glViewport(0, 0, mWidth, mHeight);
  mDirty = true;
}

void RenderTarget::resolve() const {
  if (!mMsFbo || !mDirty) return;
  glBlitNamedFramebuffer(mMsFbo, mFbo, 0, 0, mWidth, mHeight, 0, 0, mWidth, mHeight,
                         GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
  mDirty = false;
}

Image RenderTarget::readColor() const {
  resolve();
  std::vector<unsigned char> px(std::size_t(mWidth) * mHeight * 4);
  std::vector<float> depth(std::size_t(mWidth) * mHeight);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(mColor, 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(px.size()), px.data());
  glGetTextureImage(mDepth, 0, GL_DEPTH_COMPONENT, GL_FLOAT, static_cast<GLsizei>(depth.size() * 4), depth.data());
  Image img(mWidth, mHeight);
  for (int y = 0; y < mHeight; ++y)
    for (int x = 0; x < mWidth; ++x) {
      const std::size_t src = std::size_t(mHeight - 1 - y) * mWidth + x;
      const unsigned char* p = &px[src * 4];
      // Reversed Z: depth 0 is the cleared far plane, nothing drawn.
      img.at(x, y) = glm::vec4(p[0] / 255.0f, p[1] / 255.0f, p[2] / 255.0f, depth[src] > 0.0f ? 1.0f : 0.0f);
    }
  return img;
}

bool RenderTarget::readDepth(std::vector<float>& out) const {
  if (mMsFbo) return false;
  out.resize(std::size_t(mWidth) * mHeight);
  glGetTextureImage(mDepth, 0, GL_DEPTH_COMPONENT, GL_FLOAT, static_cast<GLsizei>(out.size() * 4), out.data());
  return true;
}

void RenderTarget::blitToWindow(int w, int h) const {
  resolve();
  // A blit alone never has Mesa look at the window's size again: after a resize its
  // framebuffer stayed as it was made (the picture shifted, cut off, beside stale
  // frames). Binding it and clearing it goes through that check.
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, w, h);
  glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glBlitNamedFramebuffer(mFbo, 0, 0, 0, mWidth, mHeight, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_LINEAR);
}

}  // namespace fv

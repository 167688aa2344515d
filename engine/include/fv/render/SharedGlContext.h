#pragma once
// A second GL context that shares objects with the render thread's, for another
// thread to make current. GpuArena creates its pages on one: on llvmpipe a new
// 128 MB buffer is zero-filled (~340 ms of page faults and memset), which used to
// stall the frame that needed the page. How the context is made belongs to the
// window system (app/GlWindow); the engine only makes it current.

namespace fv {

class SharedGlContext {
 public:
  virtual ~SharedGlContext() = default;
  // Makes the context current on the calling thread / releases it from that thread.
  virtual void makeCurrent() = 0;
  virtual void release() = 0;
};

}  // namespace fv

#pragma once
// A second GL context that shares objects with the render thread's, for another
// thread to make current. GpuArena creates its pages on one: on llvmpipe a new
// 128 MB buffer is zero-filled (~340 ms of page faults and memset), which used to
// stall the frame that needed the page. How the context is made belongs to the
// window system (app/GlWindow); the engine only makes it current.

#include <mutex>

namespace fv {

class SharedGlContext {
 public:
  virtual ~SharedGlContext() = default;
  // Makes the context current on the calling thread for the scope's life. A context
  // may be current on one thread at a time: other scopes (several arenas' workers,
  // say, of renderers alive together) wait for it.
  class Scope {
   public:
    explicit Scope(SharedGlContext& c) : mContext(c), mLock(c.mMutex) { mContext.makeCurrent(); }
    ~Scope() { mContext.release(); }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    SharedGlContext& mContext;
    std::lock_guard<std::mutex> mLock;
  };

 protected:
  // Makes the context current on / releases it from the calling thread.
  virtual void makeCurrent() = 0;
  virtual void release() = 0;

 private:
  std::mutex mMutex;
};

}  // namespace fv

//! A provider behind the response cache: a hit answers at once (marked
//! `cached`, no request sent, no limiter slot taken); a miss asks the inner
//! provider and stores the reply. Errors are never stored.

use super::cache::{Cache, CacheMode};
use super::error::LlmError;
use super::provider::{BoxFuture, Observer, Provider};
use super::reply::Reply;
use super::request::ChatRequest;
use std::sync::{Arc, Mutex};

/// `inner` with a cache in front.
pub struct CachedProvider {
    inner: Arc<dyn Provider>,
    cache: Arc<Cache>,
    mode: CacheMode,
    write_errors: Mutex<Vec<LlmError>>,
}

impl CachedProvider {
    pub fn new(inner: Arc<dyn Provider>, cache: Arc<Cache>, mode: CacheMode) -> Self {
        CachedProvider {
            inner,
            cache,
            mode,
            write_errors: Mutex::new(Vec::new()),
        }
    }

    /// Failed cache writes since the last call. A failed write does not fail
    /// the request (the reply was paid for); the caller shows these instead.
    pub fn take_write_errors(&self) -> Vec<LlmError> {
        std::mem::take(&mut *self.write_errors.lock().expect("write error lock"))
    }

    async fn complete_inner(
        &self,
        request: &ChatRequest,
        observe: Observer<'_>,
    ) -> Result<Reply, LlmError> {
        let material = match self.mode {
            CacheMode::Off => None,
            _ => self.inner.cache_material(request),
        };
        let Some(material) = material else {
            return self.inner.complete_observed(request, observe).await;
        };
        let key = Cache::key(&material);
        if self.mode == CacheMode::ReadWrite
            && let Some(hit) = self.cache.get(&key)?
        {
            return Ok(hit);
        }
        let reply = self.inner.complete_observed(request, observe).await?;
        if let Err(e) = self.cache.put(&key, &material, &reply) {
            self.write_errors.lock().expect("write error lock").push(e);
        }
        Ok(reply)
    }
}

impl Provider for CachedProvider {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn concurrency(&self) -> usize {
        self.inner.concurrency()
    }

    fn cache_material(&self, request: &ChatRequest) -> Option<serde_json::Value> {
        self.inner.cache_material(request)
    }

    fn complete_observed<'a>(
        &'a self,
        request: &'a ChatRequest,
        observe: Observer<'a>,
    ) -> BoxFuture<'a, Result<Reply, LlmError>> {
        Box::pin(self.complete_inner(request, observe))
    }
}

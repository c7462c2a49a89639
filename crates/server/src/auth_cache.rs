//! The authentication caches of one server ([`AuthCache`]): verified tokens (for
//! [`TOKEN_CACHE_TTL`], keyed by the store's auth epoch), the rate buckets of tokens, users and
//! anonymous addresses ([`RateLimit`]), and when each token's last use was written. Below both
//! crate::auth, which consults it on every request, and crate::state, which holds it.

use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rotorsweep_store::{token_hash, Identity, Store};

use crate::error::ApiError;

/// How long a verified token is trusted without asking the database again (see the module
/// docs for what this means for revocation).
pub const TOKEN_CACHE_TTL: Duration = Duration::from_secs(2);

/// How often a token's last-use time is written at most.
pub const LAST_USED_EVERY: Duration = Duration::from_secs(60);

/// The most tokens the cache holds; past it the cache is emptied (a flood of distinct valid
/// tokens is not a pattern worth an LRU).
const CACHE_CAPACITY: usize = 10_000;

/// The most rate buckets kept. Past it the full ones (idle long enough to have refilled, so
/// forgetting them changes nothing) are dropped; if that is not enough (a flood from distinct
/// addresses), all are, which forgives the callers of the moment once.
const BUCKET_CAPACITY: usize = 100_000;

/// A token bucket: `per_second` requests a second on average, bursts of `burst` (the limit of
/// a token, of a user, or of an anonymous caller's address).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RateLimit {
    /// Refill rate, requests per second (> 0).
    pub per_second: u32,
    /// Bucket size, requests (>= 1).
    pub burst: u32,
}

/// Whose request budget a bucket holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Bucket {
    /// A token, by id.
    Token(i64),
    /// A user, by id: all of the user's tokens together.
    User(i64),
    /// Anonymous readers from one address ([`address_key`]; None: no address known).
    Address(Option<IpAddr>),
}

/// The authentication caches of one server: verified tokens, rate buckets, last-use writes.
#[derive(Debug, Default)]
pub(crate) struct AuthCache {
    /// SHA-256 of the token -> identity, when verified, at which auth epoch.
    verified: Mutex<HashMap<String, (Identity, Instant, u64)>>,
    /// Bucket -> (requests left, last refill, its limit).
    buckets: Mutex<HashMap<Bucket, (f64, Instant, RateLimit)>>,
    /// Token id -> when its last use was last written.
    touched: Mutex<HashMap<i64, Instant>>,
}

impl AuthCache {
    /// The identity of `token`, from the cache or the store; None when it does not
    /// authenticate (unknown, revoked, expired, disabled by a failed verification, user disabled).
    pub(crate) async fn verify(
        &self,
        store: &Store,
        token: &str,
    ) -> Result<Option<Identity>, ApiError> {
        let hash = token_hash(token);
        let epoch = store.auth_epoch();
        let now = Instant::now();
        let now_ms = unix_ms();
        if let Some((id, at, e)) = self.verified.lock().expect("token cache").get(&hash) {
            let expired = id.expires_at_ms.is_some_and(|ms| ms <= now_ms);
            if *e == epoch && now.duration_since(*at) < TOKEN_CACHE_TTL && !expired {
                return Ok(Some(id.clone()));
            }
        }
        let found = store.authenticate_token(token).await?;
        let mut cache = self.verified.lock().expect("token cache");
        match &found {
            // An epoch that moved while the store was asked may mean a revocation raced this
            // lookup: answer from the lookup, but do not cache it.
            Some(id) if store.auth_epoch() == epoch => {
                if cache.len() >= CACHE_CAPACITY {
                    cache.clear();
                }
                cache.insert(hash, (id.clone(), now, epoch));
            }
            _ => {
                cache.remove(&hash);
            }
        }
        Ok(found)
    }

    /// Takes one request from each of `wanted`'s buckets, all of them or none (a refusal costs
    /// no bucket anything); Err(seconds until every one has a request again) when one is empty.
    pub(crate) fn take(&self, wanted: &[(Bucket, RateLimit)]) -> Result<(), u64> {
        let now = Instant::now();
        let mut buckets = self.buckets.lock().expect("rate buckets");
        if buckets.len() >= BUCKET_CAPACITY && wanted.iter().any(|(b, _)| !buckets.contains_key(b))
        {
            // The full buckets are the idle ones: dropping them changes no answer.
            buckets.retain(|_, (left, last, limit)| {
                *left + now.duration_since(*last).as_secs_f64() * f64::from(limit.per_second)
                    < f64::from(limit.burst)
            });
            if buckets.len() >= BUCKET_CAPACITY {
                buckets.clear();
            }
        }
        let mut wait = 0u64;
        for (bucket, limit) in wanted {
            let rate = f64::from(limit.per_second.max(1));
            let burst = f64::from(limit.burst.max(1));
            let (left, last, kept) = buckets.entry(*bucket).or_insert((burst, now, *limit));
            let refill = now.duration_since(*last).as_secs_f64() * rate;
            *left = (*left + refill).min(burst);
            *last = now;
            *kept = *limit;
            if *left < 1.0 {
                wait = wait.max(((1.0 - *left) / rate).ceil().max(1.0) as u64);
            }
        }
        if wait > 0 {
            return Err(wait);
        }
        for (bucket, _) in wanted {
            if let Some((left, _, _)) = buckets.get_mut(bucket) {
                *left -= 1.0;
            }
        }
        Ok(())
    }

    /// Whether the token's last use is due to be written now (and marks it written).
    pub(crate) fn due_for_touch(&self, id: &Identity) -> bool {
        let now = Instant::now();
        let mut touched = self.touched.lock().expect("touch times");
        if let Some(at) = touched.get(&id.token_id) {
            if now.duration_since(*at) < LAST_USED_EVERY {
                return false;
            }
        } else if id
            .last_used_ms
            .is_some_and(|ms| unix_ms() - ms < LAST_USED_EVERY.as_millis() as i64)
        {
            touched.insert(id.token_id, now);
            return false;
        }
        touched.insert(id.token_id, now);
        true
    }
}

/// Now, unix milliseconds (what the store's times are).
pub(crate) fn unix_ms() -> i64 {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    i64::try_from(d.as_millis()).unwrap_or(i64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_bucket_allows_the_burst_then_asks_to_wait() {
        let cache = AuthCache::default();
        let limit = RateLimit {
            per_second: 1,
            burst: 3,
        };
        for _ in 0..3 {
            assert_eq!(cache.take(&[(Bucket::Token(7), limit)]), Ok(()));
        }
        // Empty: one request needs up to 1 s of refill (less the instant that passed).
        assert_eq!(cache.take(&[(Bucket::Token(7), limit)]), Err(1));
        // Another token has its own bucket.
        assert_eq!(cache.take(&[(Bucket::Token(8), limit)]), Ok(()));
    }

    #[test]
    fn a_user_bucket_is_shared_by_the_users_tokens_and_a_refusal_costs_nothing() {
        let cache = AuthCache::default();
        let token = RateLimit {
            per_second: 1,
            burst: 3,
        };
        let user = RateLimit {
            per_second: 1,
            burst: 4,
        };
        let call = |t: i64| cache.take(&[(Bucket::Token(t), token), (Bucket::User(1), user)]);
        // Four tokens of user 1: the user's 4 requests, then none, whichever token asks.
        for t in 0..4 {
            assert_eq!(call(t), Ok(()));
        }
        assert!(call(4).is_err());
        assert!(call(0).is_err());
        // The refused calls took nothing from token 5's bucket: it still holds 3 for user 2.
        for _ in 0..3 {
            assert_eq!(
                cache.take(&[(Bucket::Token(5), token), (Bucket::User(2), user)]),
                Ok(())
            );
        }
    }
}

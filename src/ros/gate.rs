//! Connection caps of a server: how many connections it holds at once, in all and from one peer
//! address, so that one host on the network cannot take every slot (ROS 1 has no
//! authentication: anything on the robot's network is a peer).

use crate::sync::LockExt;
use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::{Arc, Mutex};

/// At most `total` connections at once, and at most `per_host` from one address.
#[derive(Debug)]
pub struct Gate {
    total: usize,
    per_host: usize,
    open: Mutex<Open>,
}

#[derive(Debug, Default)]
struct Open {
    total: usize,
    /// Only hosts with a connection open (so at most `total` entries).
    by_host: HashMap<IpAddr, usize>,
}

/// Why a connection was not let in.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum Full {
    /// Every slot is taken.
    #[error("{0} connections are open")]
    Total(usize),
    /// The peer's address has its share.
    #[error("{1} connections from {0} are open")]
    Host(IpAddr, usize),
}

/// One open connection; its slot is given back when dropped.
#[derive(Debug)]
pub struct Pass {
    gate: Arc<Gate>,
    ip: IpAddr,
}

impl Gate {
    /// A gate for `total` connections, `per_host` of them from one address.
    pub fn new(total: usize, per_host: usize) -> Arc<Self> {
        Arc::new(Self { total, per_host: per_host.min(total), open: Mutex::new(Open::default()) })
    }

    /// Takes a slot for a connection from `ip`, if there is one.
    pub fn enter(self: &Arc<Self>, ip: IpAddr) -> Result<Pass, Full> {
        let mut o = self.open.locked();
        if o.total >= self.total {
            return Err(Full::Total(self.total));
        }
        let n = o.by_host.entry(ip).or_insert(0);
        if *n >= self.per_host {
            return Err(Full::Host(ip, self.per_host));
        }
        *n += 1;
        o.total += 1;
        Ok(Pass { gate: self.clone(), ip })
    }

    /// Connections open now.
    pub fn open(&self) -> usize {
        self.open.locked().total
    }
}

impl Drop for Pass {
    fn drop(&mut self) {
        let mut o = self.gate.open.locked();
        o.total = o.total.saturating_sub(1);
        if let Some(n) = o.by_host.get_mut(&self.ip) {
            *n = n.saturating_sub(1);
            if *n == 0 {
                o.by_host.remove(&self.ip);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_in_all_and_per_host() {
        let g = Gate::new(3, 2);
        let a: IpAddr = [10, 0, 0, 1].into();
        let b: IpAddr = [10, 0, 0, 2].into();
        let a1 = g.enter(a).unwrap();
        let _a2 = g.enter(a).unwrap();
        assert_eq!(g.enter(a).unwrap_err(), Full::Host(a, 2));
        let _b1 = g.enter(b).unwrap();
        assert_eq!(g.enter(b).unwrap_err(), Full::Total(3));
        drop(a1);
        assert_eq!(g.open(), 2);
        let _a3 = g.enter(a).unwrap();
        assert_eq!(g.open(), 3);
    }

    #[test]
    fn hosts_without_connections_are_forgotten() {
        let g = Gate::new(4, 4);
        for i in 0..100u8 {
            drop(g.enter([10, 0, 1, i].into()).unwrap());
        }
        assert!(g.open.lock().unwrap().by_host.is_empty());
    }
}

//! The key an address is counted by, wherever the server counts by address: the connection
//! caps per address (crate::connections) and the rate buckets of anonymous readers
//! (crate::auth). One rule, so that the two cannot disagree on who one host is.

use std::net::IpAddr;

/// The key of a peer address: an IPv4 address whole (an IPv4-mapped IPv6 address is its IPv4
/// address), an IPv6 address by its /64 (one host is usually given a whole /64, so keying by
/// the full address would give it 2^64 keys).
pub(crate) fn address_key(ip: IpAddr) -> IpAddr {
    match ip.to_canonical() {
        IpAddr::V6(v6) => {
            let bits = u128::from(v6) & !((1u128 << 64) - 1);
            IpAddr::V6(bits.into())
        }
        v4 => v4,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_ipv6_host_is_keyed_by_its_64_and_a_mapped_ipv4_by_its_ipv4() {
        let a: IpAddr = "2001:db8:1:2:aaaa::1".parse().unwrap();
        let b: IpAddr = "2001:db8:1:2:ffff::9".parse().unwrap();
        let c: IpAddr = "2001:db8:1:3::1".parse().unwrap();
        assert_eq!(address_key(a), address_key(b));
        assert_ne!(address_key(a), address_key(c));
        let mapped: IpAddr = "::ffff:192.0.2.7".parse().unwrap();
        assert_eq!(address_key(mapped), "192.0.2.7".parse::<IpAddr>().unwrap());
        let v4: IpAddr = "10.0.0.7".parse().unwrap();
        assert_eq!(address_key(v4), v4);
    }
}

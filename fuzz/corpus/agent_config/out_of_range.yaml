server: {auth: none}
safety: {deadman_ms: 5}

server: {auth: none}
camra: {}

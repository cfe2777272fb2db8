server:
  listen: "[::1]:7400"
  auth: none
merlin: {device: ""}

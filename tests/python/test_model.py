import armkit

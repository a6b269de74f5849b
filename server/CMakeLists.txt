# The server's libraries, dependencies one way (docs/architecture.md):
#   api (interfaces, service and topic tables) <- net (Beast) and <- app (pipeline);
#   bench and cli use everything.
add_subdirectory(api)
add_subdirectory(net)
add_subdirectory(app)
add_subdirectory(bench)
add_subdirectory(cli)

// The tcp plugin's one component, the tcp transport (see README.md).
#include "rhr/sdk/plugin.hpp"
#include "tcp_transport.hpp"

RHR_REGISTER_COMPONENT(rhr::plugins::TcpTransport, tcp, RHR_PLUGIN_VERSION)

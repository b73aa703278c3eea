"""A peer on another host, as a ferrobase node sees it: its sockets are bound to 127.0.0.2.

  other_host.py subscribe HOST PORT TOPIC  -- a TCPROS handshake, then one message:
                                              prints `message <bytes>`
  other_host.py getpid URI                 -- the slave API's getPid: prints `pid <pid> <seconds>`

Exits non-zero with the reason when refused or closed.
"""
import http.client
import socket
import struct
import sys
import time
import xmlrpc.client

SOURCE = ('127.0.0.2', 0)


def subscribe(host, port, topic):
    s = socket.socket()
    s.settimeout(20)
    s.bind(SOURCE)
    s.connect((host, int(port)))
    fields = [b'callerid=/other_host', b'topic=' + topic.encode(), b'md5sum=*', b'type=*']
    body = b''.join(struct.pack('<I', len(f)) + f for f in fields)
    s.sendall(struct.pack('<I', len(body)) + body)

    def exact(n):
        b = b''
        while len(b) < n:
            c = s.recv(n - len(b))
            if not c:
                raise SystemExit('closed after %d of %d bytes' % (len(b), n))
            b += c
        return b

    hdr = exact(struct.unpack('<I', exact(4))[0])
    if b'error=' in hdr:
        raise SystemExit(hdr.decode('utf8', 'replace'))
    msg = exact(struct.unpack('<I', exact(4))[0])
    print('message', len(msg), flush=True)


class FromOtherHost(xmlrpc.client.Transport):
    def make_connection(self, host):
        c = http.client.HTTPConnection(host, timeout=10, source_address=SOURCE)
        self._connection = host, c
        return c


def getpid(uri):
    proxy = xmlrpc.client.ServerProxy(uri, transport=FromOtherHost())
    t0 = time.monotonic()
    code, msg, pid = proxy.getPid('/other_host')
    took = time.monotonic() - t0
    if code != 1:
        raise SystemExit('getPid: %s' % msg)
    print('pid', pid, '%.4f' % took, flush=True)


if __name__ == '__main__':
    {'subscribe': subscribe, 'getpid': getpid}[sys.argv[1]](*sys.argv[2:])

/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::runLock

Description
    One run per case folder. The master rank takes an exclusive flock(2) on
    <case>/.sediFoamRs.lock before the solver opens any output (the bridge's
    snapshots, timing and particle tables, LAMMPS's log), and holds it for the
    run. The operating system releases the lock when the process ends,
    however it ends (kill -9 included), so the file left behind never blocks
    the next run or a restart; the file holds the holder's pid, host and start
    time for the message. A second run in the folder stops here with an error
    on every rank, before it has truncated anything of the first's.

\*---------------------------------------------------------------------------*/

#ifndef runLock_H
#define runLock_H

#include "Time.H"
#include "clock.H"
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace Foam
{

class runLock
{
    int fd_;

public:

    explicit runLock(const Time& runTime)
    :
        fd_(-1)
    {
        const fileName path(runTime.globalPath()/".sediFoamRs.lock");
        string refusal;  // why the lock was not taken; empty when it was
        if (Pstream::master())
        {
            fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
            if (fd_ < 0)
            {
                refusal = "it cannot be opened (" + string(std::strerror(errno)) + ")";
            }
            else if (::flock(fd_, LOCK_EX | LOCK_NB) != 0)
            {
                const int why = errno;
                char held[256] = {0};
                const ssize_t n = ::pread(fd_, held, sizeof(held) - 1, 0);
                ::close(fd_);
                fd_ = -1;
                refusal = why == EWOULDBLOCK
                    ? "another run holds it (" + string(n > 0 ? held : "holder unknown") + ")"
                    : "it cannot be locked (" + string(std::strerror(why)) + ")";
            }
            else
            {
                const std::string holder =
                    "pid " + std::to_string(::getpid()) + " on " + std::string(hostName()) + ", started "
                  + clock::dateTime();
                if
                (
                    ::ftruncate(fd_, 0) != 0
                 || ::pwrite(fd_, holder.c_str(), holder.size(), 0) < 0
                )
                {
                    WarningInFunction
                        << "the run holds " << path << " but could not note itself in it ("
                        << std::strerror(errno) << ")" << endl;
                }
            }
        }
        Pstream::scatter(refusal);
        if (!refusal.empty())
        {
            FatalErrorInFunction
                << "the case folder " << runTime.globalPath()
                << " is not free for this run: " << path << ": " << refusal.c_str()
                << ". Wait for that run to end, or run in a copy of the case. This run wrote nothing."
                << exit(FatalError);
        }
    }

    ~runLock()
    {
        if (fd_ >= 0)
        {
            ::close(fd_);  // releases the flock
        }
    }

    runLock(const runLock&) = delete;
    void operator=(const runLock&) = delete;
};

} // End namespace Foam

#endif
